* ACME 2N7000 N-channel enhancement MOSFET, PSpice model card (written for the reflexsim tests
* in vendor style: parameters PSpice accepts but ngspice ignores, such as RDS and RG, included)
.MODEL ACME2N7000 NMOS(LEVEL=3 VTO=2.0 KP=0.52 THETA=0.25 RD=0.25 RS=0.12 RDS=60MEG
+ RG=273 IS=1E-14 CBD=35P CGSO=10P CGDO=2P TOX=100N)
