/* The FMI 3.0 functions Integrator3 does not implement (fmpy loads every one): each logs
   nothing and returns fmi3Error.  A translation unit of its own, without fmi3Functions.h, so
   that one definition serves every signature (the caller passes arguments, none are read). */
#define STUB(name) __attribute__((visibility("default"))) int name(void) { return 3; }
#define NAMES(X) \
    X(fmi3InstantiateModelExchange) X(fmi3InstantiateScheduledExecution) X(fmi3EnterEventMode) \
    X(fmi3GetFloat32) X(fmi3GetInt8) X(fmi3GetUInt8) X(fmi3GetInt16) X(fmi3GetUInt16) \
    X(fmi3GetUInt32) X(fmi3GetInt64) X(fmi3GetBoolean) X(fmi3GetString) X(fmi3GetBinary) \
    X(fmi3GetClock) X(fmi3SetFloat32) X(fmi3SetInt8) X(fmi3SetUInt8) X(fmi3SetInt16) \
    X(fmi3SetUInt16) X(fmi3SetUInt32) X(fmi3SetInt64) X(fmi3SetBoolean) X(fmi3SetString) \
    X(fmi3SetBinary) X(fmi3SetClock) X(fmi3GetNumberOfVariableDependencies) \
    X(fmi3GetVariableDependencies) X(fmi3GetFMUState) X(fmi3SetFMUState) X(fmi3FreeFMUState) \
    X(fmi3SerializedFMUStateSize) X(fmi3SerializeFMUState) X(fmi3DeserializeFMUState) \
    X(fmi3GetDirectionalDerivative) X(fmi3GetAdjointDerivative) X(fmi3GetIntervalDecimal) \
    X(fmi3GetIntervalFraction) X(fmi3GetShiftDecimal) X(fmi3GetShiftFraction) \
    X(fmi3SetIntervalDecimal) X(fmi3SetIntervalFraction) X(fmi3SetShiftDecimal) \
    X(fmi3SetShiftFraction) X(fmi3EvaluateDiscreteStates) X(fmi3UpdateDiscreteStates) \
    X(fmi3EnterContinuousTimeMode) X(fmi3CompletedIntegratorStep) X(fmi3SetTime) \
    X(fmi3SetContinuousStates) X(fmi3GetContinuousStateDerivatives) X(fmi3GetEventIndicators) \
    X(fmi3GetContinuousStates) X(fmi3GetNominalsOfContinuousStates) \
    X(fmi3GetNumberOfEventIndicators) X(fmi3GetNumberOfContinuousStates) X(fmi3EnterStepMode) \
    X(fmi3GetOutputDerivatives) X(fmi3ActivateModelPartition)
NAMES(STUB)
