/* Every function this library exports, declared with the type the FMI 2.0.4 and FMI 3.0
 * headers give it (`extern fmi2DoStepTYPE fmi2DoStep;`), compiled with -Wall -Werror and
 * linked against the library: a name of the standard that the library does not export, or
 * exports misspelt, fails to link, and calling through these declarations calls the
 * exports with the headers' prototypes. The C compiler does not see the Rust signatures
 * here; tests/export_signatures.rs compares those with the headers in a C file of its own.
 *
 * Prints each checked name, one per line; tests/export_signatures.rs compares them with the
 * library's dynamic symbols and with the function types the headers define, so an export
 * without a line here, or a line here for a function the standard lacks, fails. */
#include <stdio.h>
#include <string.h>

#include "fmi2/fmi2FunctionTypes.h"
#include "fmi3/fmi3FunctionTypes.h"

#define FMI2_EXPORTS(X) \
    X(fmi2CancelStep) \
    X(fmi2CompletedIntegratorStep) \
    X(fmi2DeSerializeFMUstate) \
    X(fmi2DoStep) \
    X(fmi2EnterContinuousTimeMode) \
    X(fmi2EnterEventMode) \
    X(fmi2EnterInitializationMode) \
    X(fmi2ExitInitializationMode) \
    X(fmi2FreeFMUstate) \
    X(fmi2FreeInstance) \
    X(fmi2GetBoolean) \
    X(fmi2GetBooleanStatus) \
    X(fmi2GetContinuousStates) \
    X(fmi2GetDerivatives) \
    X(fmi2GetDirectionalDerivative) \
    X(fmi2GetEventIndicators) \
    X(fmi2GetFMUstate) \
    X(fmi2GetInteger) \
    X(fmi2GetIntegerStatus) \
    X(fmi2GetNominalsOfContinuousStates) \
    X(fmi2GetReal) \
    X(fmi2GetRealOutputDerivatives) \
    X(fmi2GetRealStatus) \
    X(fmi2GetStatus) \
    X(fmi2GetString) \
    X(fmi2GetStringStatus) \
    X(fmi2GetTypesPlatform) \
    X(fmi2GetVersion) \
    X(fmi2Instantiate) \
    X(fmi2NewDiscreteStates) \
    X(fmi2Reset) \
    X(fmi2SerializeFMUstate) \
    X(fmi2SerializedFMUstateSize) \
    X(fmi2SetBoolean) \
    X(fmi2SetContinuousStates) \
    X(fmi2SetDebugLogging) \
    X(fmi2SetFMUstate) \
    X(fmi2SetInteger) \
    X(fmi2SetReal) \
    X(fmi2SetRealInputDerivatives) \
    X(fmi2SetString) \
    X(fmi2SetTime) \
    X(fmi2SetupExperiment) \
    X(fmi2Terminate)

#define FMI3_EXPORTS(X) \
    X(fmi3ActivateModelPartition) \
    X(fmi3CompletedIntegratorStep) \
    X(fmi3DeserializeFMUState) \
    X(fmi3DoStep) \
    X(fmi3EnterConfigurationMode) \
    X(fmi3EnterContinuousTimeMode) \
    X(fmi3EnterEventMode) \
    X(fmi3EnterInitializationMode) \
    X(fmi3EnterStepMode) \
    X(fmi3EvaluateDiscreteStates) \
    X(fmi3ExitConfigurationMode) \
    X(fmi3ExitInitializationMode) \
    X(fmi3FreeFMUState) \
    X(fmi3FreeInstance) \
    X(fmi3GetAdjointDerivative) \
    X(fmi3GetBinary) \
    X(fmi3GetBoolean) \
    X(fmi3GetClock) \
    X(fmi3GetContinuousStateDerivatives) \
    X(fmi3GetContinuousStates) \
    X(fmi3GetDirectionalDerivative) \
    X(fmi3GetEventIndicators) \
    X(fmi3GetFMUState) \
    X(fmi3GetFloat32) \
    X(fmi3GetFloat64) \
    X(fmi3GetInt16) \
    X(fmi3GetInt32) \
    X(fmi3GetInt64) \
    X(fmi3GetInt8) \
    X(fmi3GetIntervalDecimal) \
    X(fmi3GetIntervalFraction) \
    X(fmi3GetNominalsOfContinuousStates) \
    X(fmi3GetNumberOfContinuousStates) \
    X(fmi3GetNumberOfEventIndicators) \
    X(fmi3GetNumberOfVariableDependencies) \
    X(fmi3GetOutputDerivatives) \
    X(fmi3GetShiftDecimal) \
    X(fmi3GetShiftFraction) \
    X(fmi3GetString) \
    X(fmi3GetUInt16) \
    X(fmi3GetUInt32) \
    X(fmi3GetUInt64) \
    X(fmi3GetUInt8) \
    X(fmi3GetVariableDependencies) \
    X(fmi3GetVersion) \
    X(fmi3InstantiateCoSimulation) \
    X(fmi3InstantiateModelExchange) \
    X(fmi3InstantiateScheduledExecution) \
    X(fmi3Reset) \
    X(fmi3SerializeFMUState) \
    X(fmi3SerializedFMUStateSize) \
    X(fmi3SetBinary) \
    X(fmi3SetBoolean) \
    X(fmi3SetClock) \
    X(fmi3SetContinuousStates) \
    X(fmi3SetDebugLogging) \
    X(fmi3SetFMUState) \
    X(fmi3SetFloat32) \
    X(fmi3SetFloat64) \
    X(fmi3SetInt16) \
    X(fmi3SetInt32) \
    X(fmi3SetInt64) \
    X(fmi3SetInt8) \
    X(fmi3SetIntervalDecimal) \
    X(fmi3SetIntervalFraction) \
    X(fmi3SetShiftDecimal) \
    X(fmi3SetShiftFraction) \
    X(fmi3SetString) \
    X(fmi3SetTime) \
    X(fmi3SetUInt16) \
    X(fmi3SetUInt32) \
    X(fmi3SetUInt64) \
    X(fmi3SetUInt8) \
    X(fmi3Terminate) \
    X(fmi3UpdateDiscreteStates)

#define DECLARE(name) extern name##TYPE name;
FMI2_EXPORTS(DECLARE)
FMI3_EXPORTS(DECLARE)

/* Each export assigned to a pointer of its header type. */
#define TYPED(name) static name##TYPE *const typed_##name = name;
FMI2_EXPORTS(TYPED)
FMI3_EXPORTS(TYPED)

struct checked {
    const char *name;
    void (*address)(void);
};

#define ENTRY(name) {#name, (void (*)(void))typed_##name},
static const struct checked checked[] = {FMI2_EXPORTS(ENTRY) FMI3_EXPORTS(ENTRY)};

int main(void) {
    /* Three calls through the header types whose answers the standards fix (fmi2Version and
     * fmi3Version of fmi2Functions.h and fmi3Functions.h, fmi2TypesPlatform). */
    if (strcmp(typed_fmi2GetVersion(), "2.0") != 0 ||
        strcmp(typed_fmi2GetTypesPlatform(), fmi2TypesPlatform) != 0 ||
        strcmp(typed_fmi3GetVersion(), "3.0") != 0) {
        printf("FAILED: a version or types platform differs from the headers'\n");
        return 1;
    }
    for (size_t i = 0; i < sizeof checked / sizeof checked[0]; i++) {
        if (checked[i].address == NULL) {
            printf("FAILED: %s has no address\n", checked[i].name);
            return 1;
        }
        printf("%s\n", checked[i].name);
    }
    return 0;
}
