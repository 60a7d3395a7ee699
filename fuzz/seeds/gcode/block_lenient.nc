; (migumi-setup part=block origin=0,0,5 u=0,1,0 v=-1,0,0 n=0,0,1 radius=1.5)
%
N10 G21 G90 G54 G64
N20 T1 M6 S10000 M3
N30 G0 X0 Y0 Z1
N40 G1 Z-2 F150 M8
N50 X3 Y3 F900
N60 G2 X3 Y3 I-3 J-3
N70 G0 Z3 M9
N80 M5
%
