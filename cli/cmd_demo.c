/* Placeholder until the demo command is implemented; its owner replaces this file. */
#include "cli.h"

#include <stdio.h>

const char *const help_demo = "usage: migumi demo ... (not implemented yet)\n";

int cmd_demo(int argc, char **argv)
{
    (void)argc;
    (void)argv;
    fprintf(stderr, "migumi demo: not implemented yet\n");
    return EXIT_FAIL;
}
