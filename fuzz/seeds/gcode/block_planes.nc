(G18 and G19 arcs, relative moves, inches, through the block from a tilted setup.)
(migumi-setup part=block setup=2 origin=0,-5,0 u=1,0,0 v=0,0,1 n=0,-1,0 r=1.5 flute=10)
G20 G90 G91.1
S12000 M3
G0 X-0.1 Y0 Z0.1
G91
G1 Z-0.2 F20
G18 G2 X0.2 Z0 I0.1 K0
G19 G3 Y0.1 Z0 J0.05 K0
G17 G1 X0.05 Y-0.05
G90 G21 G1 X1 Y1 Z-3 F500
G90.1 G2 X3 Y1 I2 J1
G0 Z5
M2
