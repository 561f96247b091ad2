// Sleeps in idle mode with interrupts on between readings: Timer0's overflow (millis(),
// every 1024 us) wakes it, so it reads once per overflow and opens above 700.
#include <avr/sleep.h>
const int CMD1 = 5, CMD2 = 6, RESET_N = 7;
bool opened = false;

void setup() {
  digitalWrite(RESET_N, HIGH);
  pinMode(RESET_N, OUTPUT);
  digitalWrite(CMD1, HIGH);
  digitalWrite(CMD2, HIGH);
  pinMode(CMD1, OUTPUT);
  pinMode(CMD2, OUTPUT);
  set_sleep_mode(SLEEP_MODE_IDLE);
}

void loop() {
  if (!opened && analogRead(A0) > 700) {
    digitalWrite(CMD2, LOW);
    opened = true;
  }
  sleep_mode();
}
