// The ADC in free-running mode (ADATE, trigger source 0) at Arduino's prescaler of 128: a
// conversion every 13 ADC clocks (104 us); loop() reads the latest result and opens above 700.
const int CMD1 = 5, CMD2 = 6, RESET_N = 7;
bool opened = false;

void setup() {
  digitalWrite(RESET_N, HIGH);
  pinMode(RESET_N, OUTPUT);
  digitalWrite(CMD1, HIGH);
  digitalWrite(CMD2, HIGH);
  pinMode(CMD1, OUTPUT);
  pinMode(CMD2, OUTPUT);
  ADMUX = _BV(REFS0);
  ADCSRB = 0;
  ADCSRA = _BV(ADEN) | _BV(ADATE) | _BV(ADSC) | _BV(ADPS2) | _BV(ADPS1) | _BV(ADPS0);
}

void loop() {
  uint8_t lo = ADCL;
  uint8_t hi = ADCH;
  if (!opened && ((uint16_t)hi << 8 | lo) > 700) {
    digitalWrite(CMD2, LOW);
    opened = true;
  }
}
