#!/usr/bin/env bash
# Runs instantiate/setup/init/step×S/state save-restore-serialize/error+reset/terminate/free N times per FMU under
# valgrind memcheck, through a small standalone C host that dlopens the FMU's shared library (as fmpy does).
#
#   scripts/valgrind_fmus.sh [-n CYCLES] [-s STEPS] [FMU ...]     (defaults: 1000 cycles, 10 steps, target/fmu/*.fmu)
#
# Exit status is non-zero if valgrind reports any error (invalid read/write, use of uninitialised values) or any
# "definitely lost" / "indirectly lost" block; the per-FMU summary is printed at the end.
set -euo pipefail
cd "$(dirname "$0")/.."
cycles=1000
steps=10
while getopts "n:s:" opt; do
    case $opt in
        n) cycles=$OPTARG ;;
        s) steps=$OPTARG ;;
        *) exit 2 ;;
    esac
done
shift $((OPTIND - 1))
fmus=("$@")
if [ ${#fmus[@]} -eq 0 ]; then
    fmus=(target/fmu/HydraulicRobot.fmu target/fmu/AdaptiveController.fmu)
fi
command -v valgrind >/dev/null || { echo "valgrind is not installed" >&2; exit 2; }

work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
cat >"$work/host.c" <<'C'
/* A minimal FMI 2.0 CS host: every call it makes must return the status it expects, else it exits 1. */
#include <dlfcn.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

typedef void *C;
typedef struct {
    void (*logger)(void *, const char *, int, const char *, const char *, ...);
    void *(*alloc)(size_t, size_t);
    void (*free)(void *);
    void (*step_finished)(void *, int);
    void *env;
} Callbacks;

static long messages;
static void logger(void *env, const char *name, int status, const char *cat, const char *msg, ...) {
    char buf[1024];
    va_list ap;
    (void)env; (void)name; (void)status; (void)cat;
    va_start(ap, msg);
    vsnprintf(buf, sizeof buf, msg, ap);
    va_end(ap);
    messages++;
}

static void *lib;
static void *sym(const char *name) {
    void *f = dlsym(lib, name);
    if (!f) { fprintf(stderr, "missing symbol %s\n", name); exit(1); }
    return f;
}
#define CHECK(call, want) do { int s_ = (call); if (s_ != (want)) { \
    fprintf(stderr, "cycle %d: %s returned %d, expected %d\n", cycle, #call, s_, (want)); exit(1); } } while (0)

int main(int argc, char **argv) {
    if (argc != 7) { fprintf(stderr, "usage: host SO GUID RESOURCE_URI CYCLES STEPS H\n"); return 2; }
    const char *guid = argv[2], *res = argv[3];
    int cycles = atoi(argv[4]), steps = atoi(argv[5]), cycle = 0;
    double h = atof(argv[6]);
    lib = dlopen(argv[1], RTLD_NOW | RTLD_LOCAL);
    if (!lib) { fprintf(stderr, "%s\n", dlerror()); return 1; }
    C (*instantiate)(const char *, int, const char *, const char *, const Callbacks *, int, int) = sym("fmi2Instantiate");
    void (*free_instance)(C) = sym("fmi2FreeInstance");
    int (*setup)(C, int, double, double, int, double) = sym("fmi2SetupExperiment");
    int (*enter)(C) = sym("fmi2EnterInitializationMode");
    int (*exit_init)(C) = sym("fmi2ExitInitializationMode");
    int (*do_step)(C, double, double, int) = sym("fmi2DoStep");
    int (*terminate)(C) = sym("fmi2Terminate");
    int (*reset)(C) = sym("fmi2Reset");
    int (*get_real)(C, const unsigned *, size_t, double *) = sym("fmi2GetReal");
    int (*get_state)(C, void **) = sym("fmi2GetFMUstate");
    int (*set_state)(C, void *) = sym("fmi2SetFMUstate");
    int (*free_state)(C, void **) = sym("fmi2FreeFMUstate");
    int (*state_size)(C, void *, size_t *) = sym("fmi2SerializedFMUstateSize");
    int (*serialize)(C, void *, char *, size_t) = sym("fmi2SerializeFMUstate");
    int (*deserialize)(C, const char *, size_t, void **) = sym("fmi2DeSerializeFMUstate");
    Callbacks cb = {logger, calloc, free, NULL, NULL};
    for (cycle = 0; cycle < cycles; cycle++) {
        char name[32];
        snprintf(name, sizeof name, "vg%d", cycle);
        C c = instantiate(name, 1, guid, res, &cb, 0, cycle % 2);
        if (!c) { fprintf(stderr, "cycle %d: instantiate failed\n", cycle); return 1; }
        CHECK(setup(c, 0, 0.0, 0.0, 1, 10.0), 0);
        CHECK(enter(c), 0);
        CHECK(exit_init(c), 0);
        void *state = NULL, *restored = NULL;
        double t = 0.0, y[4];
        unsigned vrs[4] = {0, 1, 2, 3};
        for (int k = 0; k < steps; k++) {
            if (k == steps / 2) CHECK(get_state(c, &state), 0);
            CHECK(do_step(c, t, h, 1), 0);
            t += h;
            CHECK(get_real(c, vrs, 4, y), 0);
        }
        size_t n = 0;
        CHECK(state_size(c, state, &n), 0);
        char *buf = malloc(n);
        CHECK(serialize(c, state, buf, n), 0);
        CHECK(deserialize(c, buf, n / 2, &restored), 3); /* truncated: rejected, error state */
        CHECK(reset(c), 0);
        CHECK(deserialize(c, buf, n, &restored), 0);
        CHECK(set_state(c, restored), 0);
        CHECK(free_state(c, &restored), 0);
        CHECK(free_state(c, &state), 0);
        free(buf);
        CHECK(do_step(c, 0.0, h, 1), 3); /* wrong communication point after the restore: error */
        CHECK(reset(c), 0);
        CHECK(setup(c, 0, 0.0, 0.0, 1, 10.0), 0);
        CHECK(enter(c), 0);
        CHECK(exit_init(c), 0);
        CHECK(do_step(c, 0.0, h, 1), 0);
        CHECK(terminate(c), 0);
        CHECK(get_state(c, &state), 0); /* allowed in terminated */
        CHECK(free_state(c, &state), 0);
        free_instance(c);
    }
    dlclose(lib);
    printf("%d cycles, %ld log messages\n", cycles, messages);
    return 0;
}
C
cc -O1 -g -Wall -Wextra -o "$work/host" "$work/host.c" -ldl

status=0
for fmu in "${fmus[@]}"; do
    name=$(basename "$fmu" .fmu)
    dir="$work/$name"
    mkdir -p "$dir"
    (cd "$dir" && unzip -q "$(realpath "$OLDPWD/$fmu")")
    guid=$(sed -n 's/.* guid="\([^"]*\)".*/\1/p' "$dir/modelDescription.xml" | head -1)
    h=$(sed -n 's/.*<DefaultExperiment[^>]* stepSize="\([^"]*\)".*/\1/p' "$dir/modelDescription.xml" | head -1)
    so=$(ls "$dir"/binaries/linux64/*.so)
    echo "== $name: $cycles cycles x $steps steps of $h s"
    if ! valgrind --leak-check=full --show-leak-kinds=definite,indirect --errors-for-leak-kinds=definite,indirect \
        --error-exitcode=1 --log-file="$work/$name.vg" \
        "$work/host" "$so" "$guid" "file://$dir/resources" "$cycles" "$steps" "$h"; then
        status=1
    fi
    grep -E "ERROR SUMMARY|no leaks are possible|definitely lost|indirectly lost|possibly lost|still reachable|in use at exit|total heap usage" \
        "$work/$name.vg" | sed 's/^==[0-9]*== */   /'
    if [ $status -ne 0 ]; then cat "$work/$name.vg" | tail -60; fi
done
exit $status
