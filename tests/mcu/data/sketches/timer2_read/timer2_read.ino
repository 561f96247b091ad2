// Timer2 in CTC mode (16 MHz / 64 / 250 = 1 kHz) reads the divider in its compare interrupt
// and opens above 700; loop() does nothing.
const int CMD1 = 5, CMD2 = 6, RESET_N = 7;
volatile bool opened = false;

ISR(TIMER2_COMPA_vect) {
  if (!opened && analogRead(A0) > 700) {
    digitalWrite(CMD2, LOW);
    opened = true;
  }
}

void setup() {
  digitalWrite(RESET_N, HIGH);
  pinMode(RESET_N, OUTPUT);
  digitalWrite(CMD1, HIGH);
  digitalWrite(CMD2, HIGH);
  pinMode(CMD1, OUTPUT);
  pinMode(CMD2, OUTPUT);
  TCCR2A = _BV(WGM21);              // CTC, TOP = OCR2A
  TCCR2B = _BV(CS22);               // clk / 64
  OCR2A = 249;
  TIMSK2 = _BV(OCIE2A);
}

void loop() {
}
