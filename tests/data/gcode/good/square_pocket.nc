%
(Square pocket: tool-centre square 10..40 x 10..40 mm, 5 mm deep, r = 3.175 mm.)
(Removed: [[30 + 2r]^2 - [4 - pi] r^2] * 5 mm^3 = a rounded square 36.35 mm wide.)
(migumi-setup part=block setup=1 origin=0,0,20 u=1,0,0 v=0,1,0 n=0,0,1 r=3.175 flute=25 plunge=300)
G21 G90 G17 G94
G91.1
G54
S18000 M3
G0 Z10.000
G0 X10 Y10
G0 Z1
G1 Z-5 F300              (plunge at the plunge feed)
G1 X40 F1200             ; zig-zag rows 5 mm apart
G1 Y15
G1 X10
G1 Y20
G1 X40
G1 Y25
G1 X10
G1 Y30
G1 X40
G1 Y35
G1 X10
G1 Y40
G1 X40
N100 G1 Y10              (finishing contour)
N110 X10
N120 Y40
N130 X40
G0 Z10
M5
M30
%
