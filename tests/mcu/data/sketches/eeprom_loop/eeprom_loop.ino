// Logs every reading to EEPROM (EEPROM.write in loop(), a ring of 256 bytes), opens above
// 700 and stops logging there. On the chip each write takes 3.3 ms (datasheet table 8-2)
// and the next one waits for it.
#include <EEPROM.h>
const int CMD1 = 5, CMD2 = 6, RESET_N = 7;
bool opened = false;
uint8_t slot = 0;

void setup() {
  digitalWrite(RESET_N, HIGH);
  pinMode(RESET_N, OUTPUT);
  digitalWrite(CMD1, HIGH);
  digitalWrite(CMD2, HIGH);
  pinMode(CMD1, OUTPUT);
  pinMode(CMD2, OUTPUT);
}

void loop() {
  if (opened) return;
  int v = analogRead(A0);
  EEPROM.write(slot++, (uint8_t)(v >> 2));
  if (v > 700) {
    digitalWrite(CMD2, LOW);
    opened = true;
  }
}
