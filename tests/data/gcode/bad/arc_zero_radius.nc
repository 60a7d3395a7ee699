(migumi-setup part=block origin=0,0,20 u=1,0,0 v=0,1,0 n=0,0,1)
G21 G90 M3 S10000
G0 X10 Y10 Z5
G2 X10 Y10 I0 J0 F100
