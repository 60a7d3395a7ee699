/* Placeholder until the slice command is implemented; its owner replaces this file. */
#include "cli.h"

#include <stdio.h>

const char *const help_slice = "usage: migumi slice ... (not implemented yet)\n";

int cmd_slice(int argc, char **argv)
{
    (void)argc;
    (void)argv;
    fprintf(stderr, "migumi slice: not implemented yet\n");
    return EXIT_FAIL;
}
