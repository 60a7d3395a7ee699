(The circle pocket of circle_ij.nc entered by a ramp and a helix instead of a plunge.)
(Ramp from the centre 2 mm down to X30, helix of radius 5 down to 4 mm, back to the)
(centre at that depth, then the rings.)
(Removed: pi [15 + r]^2 * 4 mm^3, as the entry stays inside the pocket.)
(migumi-setup part=block origin=0,0,20 u=1,0,0 v=0,1,0 n=0,0,1)
G21 G90 G17
S18000 M3
G0 Z5
G0 X25 Y25
G1 Z0 F200
G1 X30 Z-2 F1000
G3 X30 Y25 Z-4 I-5 J0
G1 X25
G1 X30
G3 X30 Y25 I-5 J0
G1 X35
G3 X35 Y25 I-10 J0
G1 X40
G3 X40 Y25 I-15 J0
G0 Z5
M30
