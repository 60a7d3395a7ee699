/* Placeholder until the mesh command is implemented; its owner replaces this file. */
#include "cli.h"

#include <stdio.h>

const char *const help_mesh = "usage: migumi mesh ... (not implemented yet)\n";

int cmd_mesh(int argc, char **argv)
{
    (void)argc;
    (void)argv;
    fprintf(stderr, "migumi mesh: not implemented yet\n");
    return EXIT_FAIL;
}
