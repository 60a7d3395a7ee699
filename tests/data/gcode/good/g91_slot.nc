(An L-shaped slot with G91 relative moves: 30 mm along X, then 20 mm along Y, 3 mm deep.)
(Removed: [2 r 50 + pi r^2 - r^2 [1 - pi/4]] * 3 mm^3.)
(migumi-setup part=block origin=0,0,20 u=1,0,0 v=0,1,0 n=0,0,1)
G21 G90 S12000 M3
G0 X10 Y10 Z1
G1 Z-3 F300
G91
G1 X30 F1200
G1 Y20
G90
G0 Z10
M30
