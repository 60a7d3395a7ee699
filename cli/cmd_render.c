/* Placeholder until the render command is implemented; its owner replaces this file. */
#include "cli.h"

#include <stdio.h>

const char *const help_render = "usage: migumi render ... (not implemented yet)\n";

int cmd_render(int argc, char **argv)
{
    (void)argc;
    (void)argv;
    fprintf(stderr, "migumi render: not implemented yet\n");
    return EXIT_FAIL;
}
