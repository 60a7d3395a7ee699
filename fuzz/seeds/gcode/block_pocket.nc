(A pocket with arcs inside the harness's 10 mm block: every move cuts.)
(migumi-setup part=block setup=1 origin=0,0,5 u=1,0,0 v=0,1,0 n=0,0,1 r=1.5 flute=8 plunge=300)
G21 G90 G17 G94
S18000 M3
G0 Z2
G0 X-2 Y-2
G1 Z-3 F300
G1 X2 F1200
G2 X3 Y-1 I0 J1
G1 Y1
G3 X2 Y2 I-1 J0
G1 X-2
G2 X-2 Y-2 R2
G3 X-2 Y-2 I2 J2 Z-4
G4 P0.5
G0 Z2
M5
M30
