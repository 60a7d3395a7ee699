(G18 arc: the tool dips along a half circle of radius 15 in the ZX plane at Y 25,)
(from X40 to X10 through Z-15; removed volume by quadrature in test_gcode_sim.c.)
(migumi-setup part=block origin=0,0,20 u=1,0,0 v=0,1,0 n=0,0,1)
G21 G90
S18000 M3
G0 X40 Y25 Z1
G1 Z0 F300
G18 G3 X10 Z0 I-15 K0 F600
G17 G0 Z10
M30
