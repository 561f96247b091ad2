// Reads on AVCC; once a reading exceeds 600 it switches to analogReference(INTERNAL) (the
// 1.1 V band gap, below the divider): its next reading is 1023 and it opens on it.
const int CMD1 = 5, CMD2 = 6, RESET_N = 7;
bool opened = false, internal = false;

void setup() {
  digitalWrite(RESET_N, HIGH);
  pinMode(RESET_N, OUTPUT);
  digitalWrite(CMD1, HIGH);
  digitalWrite(CMD2, HIGH);
  pinMode(CMD1, OUTPUT);
  pinMode(CMD2, OUTPUT);
}

void loop() {
  int v = analogRead(A0);
  if (!internal && v > 600) {
    analogReference(INTERNAL);
    internal = true;
  } else if (internal && !opened && v > 700) {
    digitalWrite(CMD2, LOW);
    opened = true;
  }
}
