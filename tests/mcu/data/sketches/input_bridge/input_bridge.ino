// Opens the bridge (10) on the first reading above 700, lets go of IN2 (D6) 10 ms later with
// pinMode(INPUT) (high-impedance: the board's IN2 takes its undriven level, high, so the
// bridge brakes), and 10 ms after that drives it again with pinMode(OUTPUT): pinMode(INPUT)
// cleared its PORT bit, so IN2 goes low and the bridge opens again.
const int CMD1 = 5, CMD2 = 6, RESET_N = 7;
bool opened = false;

void setup() {
  digitalWrite(RESET_N, HIGH);
  pinMode(RESET_N, OUTPUT);
  digitalWrite(CMD1, HIGH);
  digitalWrite(CMD2, HIGH);
  pinMode(CMD1, OUTPUT);
  pinMode(CMD2, OUTPUT);
}

void loop() {
  if (!opened && analogRead(A0) > 700) {
    digitalWrite(CMD2, LOW);
    opened = true;
    delay(10);
    pinMode(CMD2, INPUT);
    delay(10);
    pinMode(CMD2, OUTPUT);
  }
}
