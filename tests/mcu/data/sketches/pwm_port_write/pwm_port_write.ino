// PWM on D6 (Timer0, OC0A) while the loop toggles D7, a pin of the same port, every 300 us:
// each digitalWrite on D7 rewrites PORTD, which on the chip leaves the PWM pin alone.
const int CMD1 = 5, CMD2 = 6, RESET_N = 7;
bool level = true;

void setup() {
  digitalWrite(RESET_N, HIGH);
  pinMode(RESET_N, OUTPUT);
  digitalWrite(CMD1, HIGH);
  pinMode(CMD1, OUTPUT);
  pinMode(CMD2, OUTPUT);
  analogWrite(CMD2, 128);
}

void loop() {
  level = !level;
  digitalWrite(RESET_N, level);
  delayMicroseconds(300);
}
