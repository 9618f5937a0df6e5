/*
 * The FMI 2 logger callback is C-variadic (printf semantics), which stable Rust cannot define.
 * This shim formats the message and hands the finished text to a Rust function whose address is
 * the first field of the environment struct the importer passes as `componentEnvironment`, so the
 * C side needs no link-time reference back into Rust.
 */
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>

typedef void (*hydroarm_fmi2_deliver_fn)(void *env, const char *instance_name, int status,
                                         const char *category, const char *text);

/* Layout prefix of the Rust `LoggerContext` (`#[repr(C)]`, first field). */
typedef struct {
    hydroarm_fmi2_deliver_fn deliver;
} hydroarm_fmi2_logger_env;

void hydroarm_fmi2_logger(void *env, const char *instance_name, int status, const char *category,
                          const char *message, ...) __attribute__((format(printf, 5, 6)));

static void deliver(void *env, const char *instance_name, int status, const char *category,
                    const char *text) {
    if (env == NULL) {
        /* The FMU did not forward componentEnvironment (a bug in the FMU); do not lose the text. */
        fprintf(stderr, "[fmi2 status %d] %s (%s): %s\n", status,
                instance_name ? instance_name : "?", category ? category : "", text);
        return;
    }
    ((hydroarm_fmi2_logger_env *)env)->deliver(env, instance_name, status, category, text);
}

void hydroarm_fmi2_logger(void *env, const char *instance_name, int status, const char *category,
                          const char *message, ...) {
    char small[512];
    char *text = small;
    va_list args;
    va_list measure;
    int needed;

    if (message == NULL) {
        deliver(env, instance_name, status, category, "");
        return;
    }

    va_start(args, message);
    va_copy(measure, args);
    needed = vsnprintf(NULL, 0, message, measure);
    va_end(measure);
    if (needed < 0) {
        va_end(args);
        /* An invalid format: pass the raw format text rather than nothing. */
        deliver(env, instance_name, status, category, message);
        return;
    }
    if ((size_t)needed >= sizeof small) {
        text = malloc((size_t)needed + 1);
        if (text == NULL) {
            va_end(args);
            deliver(env, instance_name, status, category, message);
            return;
        }
    }
    vsnprintf(text, (size_t)needed + 1, message, args);
    va_end(args);
    deliver(env, instance_name, status, category, text);
    if (text != small) {
        free(text);
    }
}
