(A straight slot in inches: X0.5 to X1.5 at Y1, 0.125 in deep.)
(Removed: [2 r 25.4 + pi r^2] * 3.175 mm^3.)
(migumi-setup part=block origin=0,0,20 u=1,0,0 v=0,1,0 n=0,0,1)
G20 G90 S12000 M3
G0 X0.5 Y1 Z0.1
G1 Z-0.125 F10
G1 X1.5 F40
G0 Z0.5
M30
