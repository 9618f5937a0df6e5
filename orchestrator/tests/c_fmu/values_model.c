/*
 * The FMI 2.0 Co-Simulation model of the value-flow tests (tests/values.rs): units, strings,
 * non-finite outputs, a parameter with a range. The units are declared only in the
 * modelDescription.xml the test writes; the model itself just moves numbers.
 *
 * Value references:
 *   Real    0 p       output     k * time, or NaN once `steps >= nan_at >= 0`
 *           1 u       input
 *           2 y       output     u (direct feedthrough)
 *           3 k       parameter  (1), at most 10: a larger value is refused with fmi2Discard
 *                                and a logged reason
 *   Integer 4 nan_at  parameter  (-1)
 *           5 steps   output     number of fmi2DoStep calls
 *   String  0 label   output     `step <steps>, "quoted"` (a comma and quotes, for CSV)
 *           1 text    input      ("")
 *           2 echo    output     text
 *           3 greeting parameter ("hello"), readable back
 */
#include <math.h>
#include <stdio.h>
#include <stddef.h>
#include <stdlib.h>
#include <string.h>

#include "../../../fmi2-import/tests/c_fmu/fmi2_types.h"

#define GUID "{orchestrator-test-values}"
#define TEXT 128

typedef struct {
    double time, u, k;
    int nan_at, steps;
    char text[TEXT], greeting[TEXT], label[TEXT];
} Data;

typedef struct {
    Data d;
    fmi2CallbackFunctions cb;
    char name[64];
} Model;

#define M ((Model *)c)

#include "../../../fmi2-import/tests/c_fmu/fmi2_boilerplate.h"

static double output_p(const Model *m) {
    if (m->d.nan_at >= 0 && m->d.steps >= m->d.nan_at) return NAN;
    return m->d.k * m->d.time;
}

static void copy_text(char *to, const char *from) {
    strncpy(to, from ? from : "", TEXT - 1);
    to[TEXT - 1] = '\0';
}

#ifdef ONCE_PER_PROCESS
/* Built so, the model declares canBeInstantiatedOnlyOncePerProcess and means it: its library
   holds one instance at a time. */
static int live;
#endif

fmi2Component fmi2Instantiate(fmi2String name, fmi2Type type, fmi2String guid, fmi2String resources,
                              const fmi2CallbackFunctions *f, fmi2Boolean visible, fmi2Boolean loggingOn) {
    Model *m;
    (void)resources; (void)visible; (void)loggingOn;
    if (f == NULL || f->logger == NULL || f->allocateMemory == NULL) return NULL;
#ifdef ONCE_PER_PROCESS
    if (live > 0) {
        f->logger(f->componentEnvironment, name, fmi2Error, "logStatusError",
                  "this library already has an instance");
        return NULL;
    }
#endif
    if (type != fmi2CoSimulation || guid == NULL || strcmp(guid, GUID) != 0) return NULL;
    m = f->allocateMemory(1, sizeof(Model));
    if (!m) return NULL;
#ifdef ONCE_PER_PROCESS
    live++;
#endif
    m->cb = *f;
    strncpy(m->name, name ? name : "", sizeof m->name - 1);
    m->d.k = 1.0;
    m->d.nan_at = -1;
    copy_text(m->d.greeting, "hello");
    return m;
}

void fmi2FreeInstance(fmi2Component c) {
    if (!c) return;
#ifdef ONCE_PER_PROCESS
    live--;
#endif
    M->cb.freeMemory(c);
}

fmi2Status fmi2EnterInitializationMode(fmi2Component c) { (void)c; return fmi2OK; }
fmi2Status fmi2Reset(fmi2Component c) { (void)c; return fmi2Error; }

fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Real v[]) {
    size_t i;
    for (i = 0; i < n; ++i) {
        switch (vr[i]) {
        case 0: v[i] = output_p(M); break;
        case 1: case 2: v[i] = M->d.u; break;
        case 3: v[i] = M->d.k; break;
        default: return bad_vr(c, "Real", vr[i]);
        }
    }
    return fmi2OK;
}

fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Real v[]) {
    size_t i;
    for (i = 0; i < n; ++i) {
        switch (vr[i]) {
        case 1: M->d.u = v[i]; break;
        case 3:
            if (!(v[i] <= 10.0)) {
                /* Logged with the status returned, as the project's own FMUs do. */
                M->cb.logger(M->cb.componentEnvironment, M->name, fmi2Discard, "logStatusDiscard",
                             "k = %g is above its maximum 10", v[i]);
                return fmi2Discard;
            }
            M->d.k = v[i];
            break;
        default: return bad_vr(c, "settable Real", vr[i]);
        }
    }
    return fmi2OK;
}

fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Integer v[]) {
    size_t i;
    for (i = 0; i < n; ++i) {
        if (vr[i] == 4) v[i] = M->d.nan_at;
        else if (vr[i] == 5) v[i] = M->d.steps;
        else return bad_vr(c, "Integer", vr[i]);
    }
    return fmi2OK;
}

fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Integer v[]) {
    size_t i;
    for (i = 0; i < n; ++i) {
        if (vr[i] == 4) M->d.nan_at = v[i];
        else return bad_vr(c, "settable Integer", vr[i]);
    }
    return fmi2OK;
}

fmi2Status fmi2GetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Boolean v[]) {
    (void)v;
    return n ? bad_vr(c, "Boolean", vr[0]) : fmi2OK;
}

fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Boolean v[]) {
    (void)v;
    return n ? bad_vr(c, "Boolean", vr[0]) : fmi2OK;
}

fmi2Status fmi2GetString(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2String v[]) {
    size_t i;
    for (i = 0; i < n; ++i) {
        switch (vr[i]) {
        case 0:
            snprintf(M->d.label, TEXT, "step %d, \"quoted\"", M->d.steps);
            v[i] = M->d.label;
            break;
        case 1: case 2: v[i] = M->d.text; break;
        case 3: v[i] = M->d.greeting; break;
        default: return bad_vr(c, "String", vr[i]);
        }
    }
    return fmi2OK;
}

fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2String v[]) {
    size_t i;
    for (i = 0; i < n; ++i) {
        if (vr[i] == 1) copy_text(M->d.text, v[i]);
        else if (vr[i] == 3) copy_text(M->d.greeting, v[i]);
        else return bad_vr(c, "settable String", vr[i]);
    }
    return fmi2OK;
}

fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate s, size_t *size) {
    (void)c; (void)s; (void)size;
    return fmi2Error;
}
fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate s, fmi2Byte out[], size_t size) {
    (void)c; (void)s; (void)out; (void)size;
    return fmi2Error;
}
fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte in[], size_t size, fmi2FMUstate *s) {
    (void)c; (void)in; (void)size; (void)s;
    return fmi2Error;
}

fmi2Status fmi2DoStep(fmi2Component c, fmi2Real t, fmi2Real h, fmi2Boolean noSetPrior) {
    (void)noSetPrior;
    M->d.time = t + h;
    M->d.steps += 1;
    return fmi2OK;
}

fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind s, fmi2Real *v) {
    if (s != fmi2LastSuccessfulTime) return fmi2Discard;
    *v = M->d.time;
    return fmi2OK;
}
fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind s, fmi2Boolean *v) { (void)c; (void)s; *v = 0; return fmi2OK; }
