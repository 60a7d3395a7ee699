/* Placeholder until the check/baseline commands are implemented; its owner replaces this file. */
#include "cli.h"

#include <stdio.h>

const char *const help_check = "usage: migumi check FILE ... (not implemented yet)\n";
const char *const help_baseline = "usage: migumi baseline FILE ... (not implemented yet)\n";

int cmd_check(int argc, char **argv)
{
    (void)argc;
    (void)argv;
    fprintf(stderr, "migumi check: not implemented yet\n");
    return EXIT_FAIL;
}

int cmd_baseline(int argc, char **argv)
{
    (void)argc;
    (void)argv;
    fprintf(stderr, "migumi baseline: not implemented yet\n");
    return EXIT_FAIL;
}
