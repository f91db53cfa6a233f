/* The FMI 2.0 logger of the tests, as a C master writes it: a real variadic function that
 * formats its message with vsnprintf and hands the text to a plain (non-variadic) callback.
 * The callback is the first field of the component environment the test gives the FMU
 * (crates/testkit/src/logger.rs: `Routed` and `LogBook` start with it). A NULL environment
 * drops the message. */
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>

typedef void (*dropjump_testkit_sink)(void *env, const char *instance, int status,
                                      const char *category, const char *format,
                                      const char *message);

void dropjump_testkit_variadic_logger(void *env, const char *instance, int status,
                                      const char *category, const char *format, ...) {
    char small[512];
    char *text = small;
    const char *message = NULL;
    va_list ap;
    if (env == NULL) return;
    if (format != NULL) {
        int n;
        va_start(ap, format);
        n = vsnprintf(small, sizeof small, format, ap);
        va_end(ap);
        if (n >= 0 && (size_t)n >= sizeof small) {
            text = malloc((size_t)n + 1);
            if (text != NULL) {
                va_start(ap, format);
                vsnprintf(text, (size_t)n + 1, format, ap);
                va_end(ap);
            } else {
                text = small; /* the first sizeof small - 1 bytes, cut */
            }
        }
        if (n >= 0) message = text;
    }
    (*(dropjump_testkit_sink *)env)(env, instance, status, category, format, message);
    if (text != small) free(text);
}
