/*
 * fmu_plant.c: a plant FMU (FMI 2.0 or 3.0 Co-Simulation) as the campaign loop's external plant.
 *
 * Hand-written driver (not generated). It dlopens the FMU's binary and calls its FMI functions
 * from C, so a campaign run with a plant FMU costs one fmiXDoStep per control period and no
 * Python: uuv_fmu_plant_reset and uuv_fmu_plant_step have the signatures of the two calls of
 * campaign_loop.c's uuv_campaign_plant, and validation/sim/plants/fmu.py puts their addresses
 * and the handle there.
 *
 * The plant contract (checked in Python from modelDescription.xml before anything runs):
 * inputs tau_u [N], tau_r [N m]; outputs x, y, psi, u, v, r (velocities over ground);
 * parameters x0, y0, psi0, u0, v0, r0, the start; optionally outputs thrust_u, thrust_r and
 * any other Real/Float64 parameters, which the run sets (uuv_fmu_plant_set_parameters).
 *
 * Per run (reset): the first run instantiates, every later one calls fmiXReset (cheaper, and
 * the instance's memory is reused); then the parameters and the start are set in the
 * Instantiated state, the experiment starts at t0, and initialization is entered and left.
 * Per period (step): set tau, doStep(t, dt), get the six outputs (and the thrust). A status
 * other than OK or Warning, or an FMU asking to terminate, fails the step with the FMU's last
 * logged message (uuv_fmu_plant_error). One handle is one instance: one thread at a time.
 */
#include <dlfcn.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi2FunctionTypes.h"
#include "fmi3FunctionTypes.h"

#define MAX_PARAMS 512
#define ERROR_LEN 512

typedef struct {
    int fmi; /* 2 or 3 */
    void *lib;
    char name[64];
    char *token;
    char *resources;
    void *inst; /* fmi2Component / fmi3Instance; NULL until the first reset */
    unsigned vr_tau[2], vr_out[6], vr_start[6], vr_thrust[2];
    int has_thrust;
    int n_par;
    unsigned vr_par[MAX_PARAMS];
    double par[MAX_PARAMS];
    char error[ERROR_LEN];
    fmi2CallbackFunctions cb2;
    /* FMI 2 */
    fmi2InstantiateTYPE *instantiate2;
    fmi2FreeInstanceTYPE *free2;
    fmi2SetupExperimentTYPE *setup2;
    fmi2EnterInitializationModeTYPE *enter2;
    fmi2ExitInitializationModeTYPE *exit2;
    fmi2ResetTYPE *reset2;
    fmi2SetRealTYPE *set2;
    fmi2GetRealTYPE *get2;
    fmi2DoStepTYPE *step2;
    /* FMI 3 */
    fmi3InstantiateCoSimulationTYPE *instantiate3;
    fmi3FreeInstanceTYPE *free3;
    fmi3EnterInitializationModeTYPE *enter3;
    fmi3ExitInitializationModeTYPE *exit3;
    fmi3ResetTYPE *reset3;
    fmi3SetFloat64TYPE *set3;
    fmi3GetFloat64TYPE *get3;
    fmi3DoStepTYPE *step3;
} fmu_plant;

static void say(fmu_plant *h, const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(h->error, ERROR_LEN, fmt, ap);
    va_end(ap);
}

/* The FMU's log: only errors and warnings are kept (the last one names why a call failed). */
static void log_fmi2(fmi2ComponentEnvironment env, fmi2String instance, fmi2Status status, fmi2String category,
                 fmi2String message, ...)
{
    fmu_plant *h = (fmu_plant *)env;
    char text[ERROR_LEN - 64];
    va_list ap;
    (void)instance;
    if (h == NULL || status < fmi2Warning) return;
    va_start(ap, message);
    vsnprintf(text, sizeof text, message != NULL ? message : "", ap);
    va_end(ap);
    say(h, "%s: %s", category != NULL ? category : "log", text);
}

static void log_fmi3(fmi3InstanceEnvironment env, fmi3Status status, fmi3String category, fmi3String message)
{
    fmu_plant *h = (fmu_plant *)env;
    if (h == NULL || status < fmi3Warning) return;
    say(h, "%s: %s", category != NULL ? category : "log", message != NULL ? message : "");
}

static char *copy(const char *s)
{
    char *out = (char *)malloc(strlen(s) + 1);
    if (out != NULL) strcpy(out, s);
    return out;
}

#define LOAD(field, symbol)                                                                    \
    do {                                                                                       \
        *(void **)(&h->field) = dlsym(h->lib, symbol);                                         \
        if (h->field == NULL) {                                                                \
            snprintf(err, (size_t)errlen, "the FMU's binary %s does not export %s", binary, symbol); \
            uuv_fmu_plant_close(h);                                                            \
            return NULL;                                                                       \
        }                                                                                      \
    } while (0)

void uuv_fmu_plant_close(void *handle);

/* A handle on the FMU's binary, or NULL with the reason in err. vr_thrust NULL: no thrust outputs. */
void *uuv_fmu_plant_open(const char *binary, int fmi, const char *token, const char *resources,
                         const unsigned *vr_tau, const unsigned *vr_out, const unsigned *vr_start,
                         const unsigned *vr_thrust, char *err, int errlen)
{
    fmu_plant *h;
    if (fmi != 2 && fmi != 3) {
        snprintf(err, (size_t)errlen, "FMI version %d: this driver runs FMI 2 and FMI 3", fmi);
        return NULL;
    }
    h = (fmu_plant *)calloc(1, sizeof *h);
    if (h == NULL) {
        snprintf(err, (size_t)errlen, "out of memory");
        return NULL;
    }
    h->fmi = fmi;
    strcpy(h->name, "uuv_campaign_plant");
    h->token = copy(token);
    h->resources = copy(resources);
    h->lib = dlopen(binary, RTLD_NOW | RTLD_LOCAL);
    if (h->lib == NULL || h->token == NULL || h->resources == NULL) {
        snprintf(err, (size_t)errlen, "cannot load %s: %s", binary, h->lib == NULL ? dlerror() : "out of memory");
        uuv_fmu_plant_close(h);
        return NULL;
    }
    memcpy(h->vr_tau, vr_tau, sizeof h->vr_tau);
    memcpy(h->vr_out, vr_out, sizeof h->vr_out);
    memcpy(h->vr_start, vr_start, sizeof h->vr_start);
    if (vr_thrust != NULL) {
        memcpy(h->vr_thrust, vr_thrust, sizeof h->vr_thrust);
        h->has_thrust = 1;
    }
    if (fmi == 2) {
        LOAD(instantiate2, "fmi2Instantiate");
        LOAD(free2, "fmi2FreeInstance");
        LOAD(setup2, "fmi2SetupExperiment");
        LOAD(enter2, "fmi2EnterInitializationMode");
        LOAD(exit2, "fmi2ExitInitializationMode");
        LOAD(reset2, "fmi2Reset");
        LOAD(set2, "fmi2SetReal");
        LOAD(get2, "fmi2GetReal");
        LOAD(step2, "fmi2DoStep");
        h->cb2.logger = log_fmi2;
        h->cb2.allocateMemory = calloc;
        h->cb2.freeMemory = free;
        h->cb2.stepFinished = NULL;
        h->cb2.componentEnvironment = h;
    } else {
        LOAD(instantiate3, "fmi3InstantiateCoSimulation");
        LOAD(free3, "fmi3FreeInstance");
        LOAD(enter3, "fmi3EnterInitializationMode");
        LOAD(exit3, "fmi3ExitInitializationMode");
        LOAD(reset3, "fmi3Reset");
        LOAD(set3, "fmi3SetFloat64");
        LOAD(get3, "fmi3GetFloat64");
        LOAD(step3, "fmi3DoStep");
    }
    return h;
}

/* The exposed parameters' values for the next resets (value references of Real/Float64 parameters). */
int uuv_fmu_plant_set_parameters(void *handle, int n, const unsigned *vr, const double *values)
{
    fmu_plant *h = (fmu_plant *)handle;
    if (n < 0 || n > MAX_PARAMS) {
        say(h, "%d parameters: at most %d", n, MAX_PARAMS);
        return -1;
    }
    h->n_par = n;
    for (int i = 0; i < n; ++i) {
        h->vr_par[i] = vr[i];
        h->par[i] = values[i];
    }
    return 0;
}

#define CHECK(call, what)                                                   \
    do {                                                                    \
        const int st_ = (int)(call);                                        \
        if (st_ > 1) { /* OK 0, Warning 1; Discard, Error, Fatal fail */    \
            char why_[ERROR_LEN];                                           \
            memcpy(why_, h->error, ERROR_LEN);                              \
            say(h, "%s returned status %d%s%s", what, st_, why_[0] ? ": " : "", why_); \
            return 1;                                                       \
        }                                                                   \
    } while (0)

int uuv_fmu_plant_reset(void *handle, const double *x0, double t0, double dt)
{
    fmu_plant *h = (fmu_plant *)handle;
    (void)dt;
    h->error[0] = '\0';
    if (h->fmi == 2) {
        if (h->inst == NULL) {
            h->inst = h->instantiate2(h->name, fmi2CoSimulation, h->token, h->resources, &h->cb2, fmi2False, fmi2False);
            if (h->inst == NULL) {
                char why[ERROR_LEN];
                memcpy(why, h->error, ERROR_LEN);
                say(h, "fmi2Instantiate failed%s%s", why[0] ? ": " : "", why);
                return 1;
            }
        } else {
            CHECK(h->reset2(h->inst), "fmi2Reset");
        }
        CHECK(h->setup2(h->inst, fmi2False, 0.0, t0, fmi2False, 0.0), "fmi2SetupExperiment");
        if (h->n_par > 0) CHECK(h->set2(h->inst, h->vr_par, (size_t)h->n_par, h->par), "fmi2SetReal (parameters)");
        CHECK(h->set2(h->inst, h->vr_start, 6, x0), "fmi2SetReal (x0, y0, psi0, u0, v0, r0)");
        CHECK(h->enter2(h->inst), "fmi2EnterInitializationMode");
        CHECK(h->exit2(h->inst), "fmi2ExitInitializationMode");
    } else {
        if (h->inst == NULL) {
            h->inst = h->instantiate3(h->name, h->token, h->resources, fmi3False, fmi3False, fmi3False, fmi3False, NULL, 0,
                                      h, log_fmi3, NULL);
            if (h->inst == NULL) {
                char why[ERROR_LEN];
                memcpy(why, h->error, ERROR_LEN);
                say(h, "fmi3InstantiateCoSimulation failed%s%s", why[0] ? ": " : "", why);
                return 1;
            }
        } else {
            CHECK(h->reset3(h->inst), "fmi3Reset");
        }
        if (h->n_par > 0) CHECK(h->set3(h->inst, h->vr_par, (size_t)h->n_par, h->par, (size_t)h->n_par), "fmi3SetFloat64 (parameters)");
        CHECK(h->set3(h->inst, h->vr_start, 6, x0, 6), "fmi3SetFloat64 (x0, y0, psi0, u0, v0, r0)");
        CHECK(h->enter3(h->inst, fmi3False, 0.0, t0, fmi3False, 0.0), "fmi3EnterInitializationMode");
        CHECK(h->exit3(h->inst), "fmi3ExitInitializationMode");
    }
    return 0;
}

int uuv_fmu_plant_step(void *handle, double t, double dt, const double *tau, double *x_next, double *thrust)
{
    fmu_plant *h = (fmu_plant *)handle;
    if (h->fmi == 2) {
        CHECK(h->set2(h->inst, h->vr_tau, 2, tau), "fmi2SetReal (tau_u, tau_r)");
        CHECK(h->step2(h->inst, t, dt, fmi2True), "fmi2DoStep");
        CHECK(h->get2(h->inst, h->vr_out, 6, x_next), "fmi2GetReal (x, y, psi, u, v, r)");
        if (h->has_thrust) CHECK(h->get2(h->inst, h->vr_thrust, 2, thrust), "fmi2GetReal (thrust_u, thrust_r)");
    } else {
        fmi3Boolean event = fmi3False, terminate = fmi3False, early = fmi3False;
        fmi3Float64 last = t;
        CHECK(h->set3(h->inst, h->vr_tau, 2, tau, 2), "fmi3SetFloat64 (tau_u, tau_r)");
        CHECK(h->step3(h->inst, t, dt, fmi3True, &event, &terminate, &early, &last), "fmi3DoStep");
        if (terminate) {
            say(h, "fmi3DoStep at t = %g asked to terminate the simulation", t);
            return 1;
        }
        CHECK(h->get3(h->inst, h->vr_out, 6, x_next, 6), "fmi3GetFloat64 (x, y, psi, u, v, r)");
        if (h->has_thrust) CHECK(h->get3(h->inst, h->vr_thrust, 2, thrust, 2), "fmi3GetFloat64 (thrust_u, thrust_r)");
    }
    if (!h->has_thrust) thrust[0] = thrust[1] = NAN;
    return 0;
}

const char *uuv_fmu_plant_error(void *handle) { return ((fmu_plant *)handle)->error; }

void uuv_fmu_plant_close(void *handle)
{
    fmu_plant *h = (fmu_plant *)handle;
    if (h == NULL) return;
    if (h->inst != NULL) {
        if (h->fmi == 2) h->free2(h->inst);
        else h->free3(h->inst);
    }
    if (h->lib != NULL) dlclose(h->lib);
    free(h->token);
    free(h->resources);
    free(h);
}
