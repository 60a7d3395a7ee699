(migumi-setup part=block foo=1)
G0 X0 Y0 Z5
