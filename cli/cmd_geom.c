/* Placeholder until the geom command is implemented; its owner replaces this file. */
#include "cli.h"

#include <stdio.h>

const char *const help_geom = "usage: migumi geom ... (not implemented yet)\n";

int cmd_geom(int argc, char **argv)
{
    (void)argc;
    (void)argv;
    fprintf(stderr, "migumi geom: not implemented yet\n");
    return EXIT_FAIL;
}
