/* The FMI 2.0 interface (Co-Simulation and Model Exchange) of the 7-DOF car of car7.h. */
#include "fmi2Functions.h"
#include "car7.h"
#include <stdio.h>

typedef struct {
    Car7 *car;
    fmi2CallbackFunctions cb;
    char name[64];
} Instance;

static void log_error(Instance *in, const char *message) {
    if (in->cb.logger)
        in->cb.logger(in->cb.componentEnvironment, in->name, fmi2Error, "logStatusError", "%s",
                      message);
}

const char *fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }
const char *fmi2GetVersion(void) { return fmi2Version; }

fmi2Component fmi2Instantiate(fmi2String name, fmi2Type type, fmi2String guid,
                              fmi2String location, const fmi2CallbackFunctions *cb,
                              fmi2Boolean visible, fmi2Boolean logging) {
    (void)type, (void)location, (void)visible, (void)logging;
    if (strcmp(guid, "{car7-fmi2-0001}") != 0) return NULL;
    Instance *in = calloc(1, sizeof(Instance));
    if (!in) return NULL;
    in->car = car7_new();
    in->cb = *cb;
    snprintf(in->name, sizeof in->name, "%s", name);
    return in;
}

void fmi2FreeInstance(fmi2Component c) {
    Instance *in = c;
    if (!in) return;
    free(in->car);
    free(in);
}

fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean on, size_t n, const fmi2String cat[]) {
    (void)c, (void)on, (void)n, (void)cat;
    return fmi2OK;
}

fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean tolDefined, fmi2Real tol,
                               fmi2Real start, fmi2Boolean stopDefined, fmi2Real stop) {
    (void)tolDefined, (void)tol, (void)stopDefined, (void)stop;
    ((Instance *)c)->car->t = start;
    return fmi2OK;
}

fmi2Status fmi2EnterInitializationMode(fmi2Component c) { (void)c; return fmi2OK; }

fmi2Status fmi2ExitInitializationMode(fmi2Component c) {
    Instance *in = c;
    if (!car7_initialise(in->car)) {
        log_error(in, "the stiffness matrix is singular: no static equilibrium");
        return fmi2Error;
    }
    return fmi2OK;
}

fmi2Status fmi2Terminate(fmi2Component c) { (void)c; return fmi2OK; }
fmi2Status fmi2Reset(fmi2Component c) {
    Instance *in = c;
    free(in->car);
    in->car = car7_new();
    return fmi2OK;
}

fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Real v[]) {
    Instance *in = c;
    for (size_t j = 0; j < n; j++)
        if (!car7_get(in->car, vr[j], &v[j])) {
            log_error(in, "fmi2GetReal: unknown value reference");
            return fmi2Error;
        }
    return fmi2OK;
}

fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                       const fmi2Real v[]) {
    Instance *in = c;
    for (size_t j = 0; j < n; j++)
        if (!car7_set(in->car, vr[j], v[j])) {
            log_error(in, "fmi2SetReal: not a parameter or input");
            return fmi2Error;
        }
    return fmi2OK;
}

/* Co-Simulation */

fmi2Status fmi2SetRealInputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                                       const fmi2Integer order[], const fmi2Real value[]) {
    Instance *in = c;
    for (size_t j = 0; j < n; j++) {
        if (order[j] != 1 || vr[j] < VR_HEIGHT || vr[j] >= VR_HEIGHT + 4) {
            log_error(in, "only first derivatives of the road heights can be set");
            return fmi2Error;
        }
        in->car->dh[vr[j] - VR_HEIGHT] = value[j];
    }
    in->car->has_dh = 1;
    return fmi2OK;
}

fmi2Status fmi2DoStep(fmi2Component c, fmi2Real t, fmi2Real h, fmi2Boolean noPrior) {
    (void)noPrior;
    Instance *in = c;
    if (fabs(t - in->car->t) > 1e-9 * (1.0 + fabs(t))) {
        log_error(in, "fmi2DoStep: the communication point is not the FMU's time");
        return fmi2Error;
    }
    if (car7_fault(t)) {
        log_error(in, "injected fault: the step from t >= 0.5 s fails");
        return fmi2Error;
    }
    car7_advance(in->car, h);
    return fmi2OK;
}

/* Model Exchange */

fmi2Status fmi2EnterEventMode(fmi2Component c) { (void)c; return fmi2OK; }

fmi2Status fmi2NewDiscreteStates(fmi2Component c, fmi2EventInfo *info) {
    (void)c;
    memset(info, 0, sizeof *info);
    return fmi2OK;
}

fmi2Status fmi2EnterContinuousTimeMode(fmi2Component c) { (void)c; return fmi2OK; }

fmi2Status fmi2CompletedIntegratorStep(fmi2Component c, fmi2Boolean noPrior,
                                       fmi2Boolean *enterEventMode, fmi2Boolean *terminate) {
    (void)c, (void)noPrior;
    *enterEventMode = fmi2False;
    *terminate = fmi2False;
    return fmi2OK;
}

fmi2Status fmi2SetTime(fmi2Component c, fmi2Real t) {
    Instance *in = c;
    if (car7_fault(t)) {
        log_error(in, "injected fault: time t >= 0.5 s is refused");
        return fmi2Error;
    }
    in->car->t = t;
    return fmi2OK;
}

fmi2Status fmi2SetContinuousStates(fmi2Component c, const fmi2Real x[], size_t n) {
    Instance *in = c;
    if (n != NX) return fmi2Error;
    memcpy(in->car->x, x, sizeof in->car->x);
    return fmi2OK;
}

fmi2Status fmi2GetContinuousStates(fmi2Component c, fmi2Real x[], size_t n) {
    Instance *in = c;
    if (n != NX) return fmi2Error;
    memcpy(x, in->car->x, sizeof in->car->x);
    return fmi2OK;
}

fmi2Status fmi2GetDerivatives(fmi2Component c, fmi2Real dx[], size_t n) {
    Instance *in = c;
    if (n != NX) return fmi2Error;
    double d[4], dd[4];
    car7_road(in->car, in->car->t, d, dd);
    car7_derivative(in->car, in->car->x, d, dd, dx);
    return fmi2OK;
}

fmi2Status fmi2GetEventIndicators(fmi2Component c, fmi2Real z[], size_t n) {
    (void)c, (void)z;
    return n == 0 ? fmi2OK : fmi2Error;
}

fmi2Status fmi2GetNominalsOfContinuousStates(fmi2Component c, fmi2Real x[], size_t n) {
    (void)c;
    for (size_t j = 0; j < n; j++) x[j] = 1.0;
    return fmi2OK;
}
