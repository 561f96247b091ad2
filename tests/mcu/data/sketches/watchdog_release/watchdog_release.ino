// Closes the gripper with the reflex disarmed (RESET D7 low, bridge 01 on D5/D6), enables
// the watchdog (60 ms) and never feeds it. After the watchdog reset its setup() sees WDRF,
// stops the watchdog and leaves every pin an input: from the reset on, the board's pull-ups
// hold the bridge in brake (11) and the 555's RESET high, so the reflex is armed again.
#include <avr/wdt.h>

void setup() {
  uint8_t cause = MCUSR;
  MCUSR = 0;
  wdt_disable();
  Serial.begin(115200);
  if (cause & _BV(WDRF)) {
    Serial.println("watchdog reset");
    return;
  }
  digitalWrite(7, LOW);
  pinMode(7, OUTPUT);
  digitalWrite(5, LOW);
  digitalWrite(6, HIGH);
  pinMode(5, OUTPUT);
  pinMode(6, OUTPUT);
  Serial.println("closing");
  wdt_enable(WDTO_60MS);
}

void loop() {
}
