/* ah_test_main.c — runs every suite and prints the closing line
 * "N passed, M failed" that CI reads; the exit code is non-zero on any failure. */
#include "ah_test.h"

#include "ah_test_suites.h" /* generated: AH_SUITE(name) for each test_NAME.c */

int ah_test_passed = 0;
int ah_test_failed = 0;

void ah_test_fail(const char *file, int line, const char *what, double got, double want, double tol)
{
    ++ah_test_failed;
    if (ah_test_failed <= 50)
        printf("FAIL %s:%d: %s (got %.17g, want %.17g, tol %.3g)\n", file, line, what, got, want, tol);
}

#define AH_SUITE(name) void ah_suite_##name(void);
AH_TEST_SUITES
#undef AH_SUITE

int main(void)
{
    int before;
#define AH_SUITE(name)                                                                   \
    before = ah_test_failed;                                                             \
    ah_suite_##name();                                                                   \
    printf("suite %-16s %s\n", #name, ah_test_failed == before ? "ok" : "FAILED");
    AH_TEST_SUITES
#undef AH_SUITE
    printf("%d passed, %d failed\n", ah_test_passed, ah_test_failed);
    return ah_test_failed == 0 ? 0 : 1;
}
