(migumi-setup part=block origin=0,0,20 u=1,0,0 v=0,1,0 n=0,0,1)
X10 Y10 Z5
