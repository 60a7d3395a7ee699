(Circle pocket with R arcs, two half circles each, clockwise and counter-clockwise.)
(Same rings as circle_ij.nc: removed pi [15 + r]^2 * 4 mm^3.)
(migumi-setup part=block origin=0,0,20 u=1,0,0 v=0,1,0 n=0,0,1)
G21 G90 G17
S18000 M3
G0 Z5
G0 X25 Y25
G1 Z-4 F200
G1 X30 F1000
G3 X20 Y25 R5
G3 X30 Y25 R5
G1 X35
G2 X15 Y25 R10
G2 X35 Y25 R10
G1 X40
G3 X10 Y25 R15
G3 X40 Y25 R-15
G0 Z5
M30
