// Drives the bridge through PORTD and DDRD directly: closes (01: D5 low, D6 high) in one
// write, then opens (10) on the first reading above 700 with one PORTD write that changes
// D5 and D6 in the same instruction: the board must see 01 -> 10, no brake or coast between.
bool opened = false;

void setup() {
  DDRD |= _BV(7);
  PORTD = (PORTD & ~_BV(5)) | _BV(6) | _BV(7);  // RESET high, bridge 01
  DDRD |= _BV(5) | _BV(6);
}

void loop() {
  if (!opened && analogRead(A0) > 700) {
    PORTD = (PORTD & ~_BV(6)) | _BV(5);          // 10: open, both pins at once
    opened = true;
  }
}
