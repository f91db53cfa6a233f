/* A master whose logger calls back into the instance that is logging: it reads a value,
 * takes a step, or frees the instance, from inside a call of that instance, through FMI 2.0
 * or FMI 3.0. The library refuses a call on an instance while another call runs on it
 * (fmiXError, one message) and defers a free to the end of the running call, whose status
 * stays its own. This program checks those statuses and what reached the logger; run under
 * valgrind it also shows that no call touches freed memory.
 *
 *   reentrant_logger MODE GUID      MODE: fmi2-get fmi2-step fmi2-free fmi3-get fmi3-step fmi3-free
 *
 * Prints the messages the logger received, one per line, and "ok" at the end; exits 1 at the
 * first failed check. tests/reentrant_calls.rs builds and runs it. */
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi2/fmi2FunctionTypes.h"
#include "fmi3/fmi3FunctionTypes.h"

extern fmi2InstantiateTYPE fmi2Instantiate;
extern fmi2FreeInstanceTYPE fmi2FreeInstance;
extern fmi2SetupExperimentTYPE fmi2SetupExperiment;
extern fmi2EnterInitializationModeTYPE fmi2EnterInitializationMode;
extern fmi2ExitInitializationModeTYPE fmi2ExitInitializationMode;
extern fmi2GetRealTYPE fmi2GetReal;
extern fmi2DoStepTYPE fmi2DoStep;
extern fmi2GetFMUstateTYPE fmi2GetFMUstate;

extern fmi3InstantiateCoSimulationTYPE fmi3InstantiateCoSimulation;
extern fmi3FreeInstanceTYPE fmi3FreeInstance;
extern fmi3EnterInitializationModeTYPE fmi3EnterInitializationMode;
extern fmi3ExitInitializationModeTYPE fmi3ExitInitializationMode;
extern fmi3GetFloat64TYPE fmi3GetFloat64;
extern fmi3DoStepTYPE fmi3DoStep;
extern fmi3GetFMUStateTYPE fmi3GetFMUState;

#define CHECK(cond)                                                                 \
    do {                                                                            \
        if (!(cond)) {                                                              \
            printf("FAILED at line %d: %s\n", __LINE__, #cond);                     \
            exit(1);                                                                \
        }                                                                           \
    } while (0)

/* F_MT, an output of the MusculotendonUnit. */
static const unsigned int F_MT = 3;
static const double H = 1e-3;

enum action { NONE, GET, STEP, FREE };

static struct {
    int fmi3;
    enum action action; /* what the logger does on each message */
    void *instance;     /* the instance it calls */
    int depth;          /* logger calls now nested */
    int max_depth;
    int calls_back;     /* calls the logger made */
    int not_error;      /* of them, those that did not return fmiXError */
    int frees;
    char messages[64][512];
    int n_messages;
} m;

static void received(const char *message) {
    printf("%s\n", message);
    if (m.n_messages < 64) {
        snprintf(m.messages[m.n_messages++], sizeof m.messages[0], "%s", message);
    }
}

static int has_message(const char *part1, const char *part2) {
    for (int i = 0; i < m.n_messages; i++) {
        if (strstr(m.messages[i], part1) && strstr(m.messages[i], part2)) return 1;
    }
    return 0;
}

/* The logger's own call into the instance. */
static void call_back(void) {
    if (m.action == NONE) return;
    m.calls_back++;
    if (m.action == FREE) {
        /* Once: the instance is gone for the master after this. */
        m.action = NONE;
        m.frees++;
        if (m.fmi3) fmi3FreeInstance(m.instance); else fmi2FreeInstance(m.instance);
        return;
    }
    int status;
    double x = 0.0;
    if (m.fmi3) {
        fmi3Boolean event, terminate, early;
        double last;
        status = m.action == GET
                     ? fmi3GetFloat64(m.instance, &F_MT, 1, &x, 1)
                     : fmi3DoStep(m.instance, 0.0, H, fmi3True, &event, &terminate, &early, &last);
        if (status != fmi3Error) m.not_error++;
    } else {
        status = m.action == GET ? fmi2GetReal(m.instance, &F_MT, 1, &x)
                                 : fmi2DoStep(m.instance, 0.0, H, fmi2True);
        if (status != fmi2Error) m.not_error++;
    }
}

static void enter(void) {
    m.depth++;
    if (m.depth > m.max_depth) m.max_depth = m.depth;
}

static void logger2(fmi2ComponentEnvironment env, fmi2String name, fmi2Status status,
                    fmi2String category, fmi2String format, ...) {
    (void)env; (void)name; (void)status; (void)category;
    char message[512];
    va_list args;
    va_start(args, format);
    vsnprintf(message, sizeof message, format, args);
    va_end(args);
    enter();
    received(message);
    call_back();
    m.depth--;
}

static void logger3(fmi3InstanceEnvironment env, fmi3Status status, fmi3String category,
                    fmi3String message) {
    (void)env; (void)status; (void)category;
    enter();
    received(message);
    call_back();
    m.depth--;
}

static fmi2CallbackFunctions callbacks = {logger2, calloc, free, NULL, NULL};

static void *instantiate(const char *guid) {
    if (m.fmi3) {
        return fmi3InstantiateCoSimulation("reentrant", guid, NULL, fmi3False, fmi3True, fmi3False,
                                           fmi3False, NULL, 0, NULL, logger3, NULL);
    }
    return fmi2Instantiate("reentrant", fmi2CoSimulation, guid, NULL, &callbacks, fmi2False,
                           fmi2True);
}

static int enter_initialization(void *c) {
    if (m.fmi3) return fmi3EnterInitializationMode(c, fmi3False, 0.0, 0.0, fmi3False, 0.0);
    CHECK(fmi2SetupExperiment(c, fmi2False, 0.0, 0.0, fmi2False, 0.0) == fmi2OK);
    return fmi2EnterInitializationMode(c);
}

static int exit_initialization(void *c) {
    return m.fmi3 ? fmi3ExitInitializationMode(c) : fmi2ExitInitializationMode(c);
}

static int step(void *c, double t) {
    if (m.fmi3) {
        fmi3Boolean event, terminate, early;
        double last;
        return fmi3DoStep(c, t, H, fmi3True, &event, &terminate, &early, &last);
    }
    return fmi2DoStep(c, t, H, fmi2True);
}

static int get(void *c, double *x) {
    return m.fmi3 ? fmi3GetFloat64(c, &F_MT, 1, x, 1) : fmi2GetReal(c, &F_MT, 1, x);
}

static void free_instance(void *c) {
    if (m.fmi3) fmi3FreeInstance(c); else fmi2FreeInstance(c);
}

static void *take_state(void *c) {
    void *state = NULL;
    int status = m.fmi3 ? fmi3GetFMUState(c, &state) : fmi2GetFMUstate(c, &state);
    CHECK(status == 0 && state != NULL);
    return state;
}

int main(int argc, char **argv) {
    CHECK(argc == 3);
    const char *mode = argv[1], *guid = argv[2];
    m.fmi3 = strncmp(mode, "fmi3", 4) == 0;
    const char *kind = mode + 5;
    enum action action = strcmp(kind, "get") == 0    ? GET
                         : strcmp(kind, "step") == 0 ? STEP
                         : strcmp(kind, "free") == 0 ? FREE
                                                     : NONE;
    CHECK(action != NONE);
    const char *refused = m.fmi3 ? (action == GET ? "fmi3GetFloat64: refused" : "fmi3DoStep: refused")
                                 : (action == GET ? "fmi2GetReal: refused" : "fmi2DoStep: refused");
    const char *exit_name = m.fmi3 ? "fmi3ExitInitializationMode" : "fmi2ExitInitializationMode";
    const char *step_name = m.fmi3 ? "fmi3DoStep" : "fmi2DoStep";

    void *c = instantiate(guid);
    CHECK(c != NULL);
    m.instance = c;
    /* A state the instance made, which a deferred free must free with it. */
    take_state(c);

    if (action == FREE) {
        /* A refused call logs its error and the logger frees the instance: the call still
         * reads the instance after logging (FMI 3.0 fills in the step's results), so the
         * free waits for its end, and it returns its own status. */
        m.action = FREE;
        CHECK(step(c, 0.0) == fmi2Error);
        CHECK(m.frees == 1);
        CHECK(has_message(step_name, "not allowed in state Instantiated"));
        /* The handle is stale now: refused without a message (an instance that is gone has
         * no logger) and without touching memory; a second free is nothing. */
        int n = m.n_messages;
        double x = 0.0;
        CHECK(get(c, &x) == fmi2Error);
        CHECK(step(c, 0.0) == fmi2Error);
        CHECK(m.n_messages == n);
        free_instance(c);
        printf("ok\n");
        return 0;
    }

    /* A refused call logs its error; the logger's call into the instance is refused in
     * turn, once with a message, and not again from inside that message. */
    m.action = action;
    CHECK(step(c, 0.0) == fmi2Error);
    CHECK(m.calls_back >= 1 && m.not_error == 0);
    CHECK(has_message(refused, step_name));
    CHECK(m.max_depth == 2);
    int refusals = 0;
    for (int i = 0; i < m.n_messages; i++) refusals += strstr(m.messages[i], refused) != NULL;
    CHECK(refusals == 1);

    /* A call that succeeds and logs an event (logging is on): its status stays fmiXOK. */
    m.action = NONE;
    CHECK(enter_initialization(c) == fmi2OK);
    m.action = action;
    int n_before = m.n_messages;
    CHECK(exit_initialization(c) == fmi2OK);
    CHECK(m.n_messages > n_before);
    CHECK(m.not_error == 0);
    CHECK(has_message(refused, exit_name));

    /* The refused calls changed nothing: the instance is initialized at t = 0 (a step taken
     * from the logger would have moved it to t = H) and works. */
    m.action = NONE;
    double x = 0.0;
    CHECK(step(c, 0.0) == fmi2OK);
    CHECK(get(c, &x) == fmi2OK);
    CHECK(x == x && x > 0.0);
    free_instance(c);
    printf("ok\n");
    return 0;
}
