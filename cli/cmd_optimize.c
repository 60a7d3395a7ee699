/* Placeholder until the optimize command is implemented; its owner replaces this file. */
#include "cli.h"

#include <stdio.h>

const char *const help_optimize = "usage: migumi optimize FILE ... (not implemented yet)\n";

int cmd_optimize(int argc, char **argv)
{
    (void)argc;
    (void)argv;
    fprintf(stderr, "migumi optimize: not implemented yet\n");
    return EXIT_FAIL;
}
