(migumi-setup part=block origin=0,0,20 u=1,0,0 v=1,0,0)
G0 X0 Y0 Z5
