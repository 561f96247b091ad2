// ADCSRA by hand with the prescaler at 16 (a 1 MHz ADC clock, 13 us a conversion instead
// of 104 us), ADSC polled in a tight loop; opens above 700.
const int CMD1 = 5, CMD2 = 6, RESET_N = 7;
bool opened = false;

static uint16_t readAdc0() {
  ADMUX = _BV(REFS0);
  ADCSRA = _BV(ADEN) | _BV(ADSC) | _BV(ADPS2);
  while (ADCSRA & _BV(ADSC)) {
  }
  uint8_t lo = ADCL;
  uint8_t hi = ADCH;
  return (uint16_t)hi << 8 | lo;
}

void setup() {
  digitalWrite(RESET_N, HIGH);
  pinMode(RESET_N, OUTPUT);
  digitalWrite(CMD1, HIGH);
  digitalWrite(CMD2, HIGH);
  pinMode(CMD1, OUTPUT);
  pinMode(CMD2, OUTPUT);
}

void loop() {
  if (!opened && readAdc0() > 700) {
    digitalWrite(CMD2, LOW);
    opened = true;
  }
}
