(Circle pocket with I/J arcs: centre 25,25, rings of 5, 10 and 15 mm, 4 mm deep.)
(Removed: pi [15 + r]^2 * 4 mm^3.)
(migumi-setup part=block origin=0,0,20 u=1,0,0 v=0,1,0 n=0,0,1)
G21 G90 G17
S18000 M3
G0 Z5
G0 X25 Y25
G1 Z-4 F200
G1 X30 F1000
G3 X30 Y25 I-5 J0
G1 X35
G3 X35 Y25 I-10 J0
G1 X40
G3 X40 Y25 I-15 J0
G0 Z5
M30
