// Holds the 555's RESET (D7) low from setup(), the reflex disarmed, and the bridge in brake
// (11); 100 ms later it lets go of RESET with pinMode(INPUT_PULLUP): the pin is an input
// again, and the board's RESET takes its undriven level (high), so the reflex is armed for
// the contact at 0.2 s. The brain never opens the bridge.
const int CMD1 = 5, CMD2 = 6, RESET_N = 7;

void setup() {
  digitalWrite(RESET_N, LOW);
  pinMode(RESET_N, OUTPUT);
  digitalWrite(CMD1, HIGH);
  digitalWrite(CMD2, HIGH);
  pinMode(CMD1, OUTPUT);
  pinMode(CMD2, OUTPUT);
  delay(100);
  pinMode(RESET_N, INPUT_PULLUP);
}

void loop() {
}
