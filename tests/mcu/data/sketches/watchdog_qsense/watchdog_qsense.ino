// Resets by its watchdog every ~16 ms (never fed) and at each boot prints the level of the
// Q-sense input D2 (the 555's Q), which the board keeps driving across the resets.
#include <avr/wdt.h>

void setup() {
  MCUSR = 0;
  Serial.begin(115200);
  digitalWrite(7, HIGH);
  pinMode(7, OUTPUT);
  Serial.print("q=");
  Serial.println(digitalRead(2));
  wdt_enable(WDTO_15MS);
}

void loop() {
}
