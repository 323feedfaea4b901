/* The FMI 2.0 logger callback: variadic (printf style), which stable Rust cannot define. It
   formats the message and passes it to twincar's Rust side (src/fmi/library.rs). */
#include <stdarg.h>
#include <stdio.h>

extern void twincar_fmi_log(const char *instance, int status, const char *category,
                            const char *message);

void twincar_fmi2_logger(void *env, const char *instance, int status, const char *category,
                         const char *format, ...) {
    char message[4096];
    va_list args;
    (void)env;
    va_start(args, format);
    vsnprintf(message, sizeof message, format ? format : "", args);
    va_end(args);
    twincar_fmi_log(instance, status, category, message);
}
