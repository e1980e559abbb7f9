<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="CChainPlant" guid="{f853f844-aad1-4c7d-8882-356d5f3c7c7d}" generationTool="gptc cplant_fmu/build_cplant.py (hand-written C)" variableNamingConvention="structured" description="Integrator chain x1' = x2, ..., x_n' = b*u + d(t) of Sec. 4.1 (RK4 inside each step); native C port of ChainPlant" author="gptc project" license="MIT">
	<CoSimulation modelIdentifier="CChainPlant" needsExecutionTool="false" canHandleVariableCommunicationStepSize="true" canInterpolateInputs="false" maxOutputDerivativeOrder="0" canRunAsynchronuously="false" canBeInstantiatedOnlyOncePerProcess="false" canNotUseMemoryManagementFunctions="true" canGetAndSetFMUstate="true" canSerializeFMUstate="true" providesDirectionalDerivative="false">
		<SourceFiles>
			<File name="cchainplant.c"/>
		</SourceFiles>
	</CoSimulation>
	<UnitDefinitions>
		<Unit name="1">
			<BaseUnit/>
		</Unit>
		<Unit name="1/s">
			<BaseUnit s="-1"/>
		</Unit>
		<Unit name="1/s2">
			<BaseUnit s="-2"/>
		</Unit>
		<Unit name="1/s3">
			<BaseUnit s="-3"/>
		</Unit>
		<Unit name="1/s4">
			<BaseUnit s="-4"/>
		</Unit>
		<Unit name="rad">
			<BaseUnit rad="1"/>
		</Unit>
		<Unit name="rad/s">
			<BaseUnit rad="1" s="-1"/>
		</Unit>
		<Unit name="s">
			<BaseUnit s="1"/>
		</Unit>
	</UnitDefinitions>
	<LogCategories>
		<Category name="logStatusWarning" description="Log messages with fmi2Warning status."/>
		<Category name="logStatusDiscard" description="Log messages with fmi2Discard status."/>
		<Category name="logStatusError" description="Log messages with fmi2Error status."/>
		<Category name="logStatusFatal" description="Log messages with fmi2Fatal status."/>
		<Category name="logAll" description="Log all messages."/>
	</LogCategories>
	<DefaultExperiment startTime="0.0" stopTime="10.0" stepSize="0.001"/>
	<ModelVariables>
		<ScalarVariable name="n" valueReference="0" description="chain order (1..5)" causality="parameter" variability="fixed" initial="exact">
			<Integer start="3"/>
		</ScalarVariable>
		<ScalarVariable name="b" valueReference="1" description="input gain b in x_n' = b*u + d" causality="parameter" variability="fixed" initial="exact">
			<Real start="100" unit="1"/>
		</ScalarVariable>
		<ScalarVariable name="substeps" valueReference="2" description="RK4 sub-steps per communication step" causality="parameter" variability="fixed" initial="exact">
			<Integer start="10"/>
		</ScalarVariable>
		<ScalarVariable name="x1_0" valueReference="3" description="initial value of x1" causality="parameter" variability="fixed" initial="exact">
			<Real start="2" unit="1"/>
		</ScalarVariable>
		<ScalarVariable name="x2_0" valueReference="4" description="initial value of x2" causality="parameter" variability="fixed" initial="exact">
			<Real start="1" unit="1/s"/>
		</ScalarVariable>
		<ScalarVariable name="x3_0" valueReference="5" description="initial value of x3" causality="parameter" variability="fixed" initial="exact">
			<Real start="0" unit="1/s2"/>
		</ScalarVariable>
		<ScalarVariable name="x4_0" valueReference="6" description="initial value of x4" causality="parameter" variability="fixed" initial="exact">
			<Real start="0" unit="1/s3"/>
		</ScalarVariable>
		<ScalarVariable name="x5_0" valueReference="7" description="initial value of x5" causality="parameter" variability="fixed" initial="exact">
			<Real start="0" unit="1/s4"/>
		</ScalarVariable>
		<ScalarVariable name="d_const" valueReference="8" description="disturbance: constant term of d; unit 1/s^n" causality="parameter" variability="fixed" initial="exact">
			<Real start="0"/>
		</ScalarVariable>
		<ScalarVariable name="d_sin_amp" valueReference="9" description="disturbance: amplitude A_s of A_s sin(w_s t + phi_s); unit 1/s^n" causality="parameter" variability="fixed" initial="exact">
			<Real start="1"/>
		</ScalarVariable>
		<ScalarVariable name="d_sin_freq" valueReference="10" description="disturbance: angular frequency w_s of the sine term" causality="parameter" variability="fixed" initial="exact">
			<Real start="1" unit="rad/s"/>
		</ScalarVariable>
		<ScalarVariable name="d_sin_phase" valueReference="11" description="disturbance: phase phi_s of the sine term" causality="parameter" variability="fixed" initial="exact">
			<Real start="0" unit="rad"/>
		</ScalarVariable>
		<ScalarVariable name="d_cos_amp" valueReference="12" description="disturbance: amplitude A_c of A_c cos(w_c t + phi_c); unit 1/s^n" causality="parameter" variability="fixed" initial="exact">
			<Real start="0"/>
		</ScalarVariable>
		<ScalarVariable name="d_cos_freq" valueReference="13" description="disturbance: angular frequency w_c of the cosine term" causality="parameter" variability="fixed" initial="exact">
			<Real start="1" unit="rad/s"/>
		</ScalarVariable>
		<ScalarVariable name="d_cos_phase" valueReference="14" description="disturbance: phase phi_c of the cosine term" causality="parameter" variability="fixed" initial="exact">
			<Real start="0" unit="rad"/>
		</ScalarVariable>
		<ScalarVariable name="d_pulse_amp" valueReference="15" description="disturbance: height of the rectangular pulse; unit 1/s^n" causality="parameter" variability="fixed" initial="exact">
			<Real start="0"/>
		</ScalarVariable>
		<ScalarVariable name="d_pulse_start" valueReference="16" description="disturbance: start time of the rectangular pulse" causality="parameter" variability="fixed" initial="exact">
			<Real start="0" unit="s"/>
		</ScalarVariable>
		<ScalarVariable name="d_pulse_width" valueReference="17" description="disturbance: duration of the rectangular pulse" causality="parameter" variability="fixed" initial="exact">
			<Real start="0" unit="s"/>
		</ScalarVariable>
		<ScalarVariable name="du_eq" valueReference="18" description="equation i of the unmatched disturbance x_i' = x_(i+1) + d_u (0 = off)" causality="parameter" variability="fixed" initial="exact">
			<Integer start="0"/>
		</ScalarVariable>
		<ScalarVariable name="du_const" valueReference="19" description="unmatched disturbance: constant term of d_u; unit 1/s^du_eq" causality="parameter" variability="fixed" initial="exact">
			<Real start="0"/>
		</ScalarVariable>
		<ScalarVariable name="du_sin_amp" valueReference="20" description="unmatched disturbance: amplitude of a sine term of d_u; unit 1/s^du_eq" causality="parameter" variability="fixed" initial="exact">
			<Real start="0"/>
		</ScalarVariable>
		<ScalarVariable name="du_sin_freq" valueReference="21" description="unmatched disturbance: angular frequency of the sine term of d_u" causality="parameter" variability="fixed" initial="exact">
			<Real start="1" unit="rad/s"/>
		</ScalarVariable>
		<ScalarVariable name="du_pulse_amp" valueReference="22" description="unmatched disturbance: height of a rectangular pulse of d_u; unit 1/s^du_eq" causality="parameter" variability="fixed" initial="exact">
			<Real start="0"/>
		</ScalarVariable>
		<ScalarVariable name="du_pulse_start" valueReference="23" description="unmatched disturbance: start time of the pulse of d_u" causality="parameter" variability="fixed" initial="exact">
			<Real start="0" unit="s"/>
		</ScalarVariable>
		<ScalarVariable name="du_pulse_width" valueReference="24" description="unmatched disturbance: duration of the pulse of d_u" causality="parameter" variability="fixed" initial="exact">
			<Real start="0" unit="s"/>
		</ScalarVariable>
		<ScalarVariable name="kick_time" valueReference="25" description="time of the state jump x &lt;- x + kick (if any)" causality="parameter" variability="fixed" initial="exact">
			<Real start="0" unit="s"/>
		</ScalarVariable>
		<ScalarVariable name="kick_x1" valueReference="26" description="jump of x1 at kick_time" causality="parameter" variability="fixed" initial="exact">
			<Real start="0" unit="1"/>
		</ScalarVariable>
		<ScalarVariable name="kick_x2" valueReference="27" description="jump of x2 at kick_time" causality="parameter" variability="fixed" initial="exact">
			<Real start="0" unit="1/s"/>
		</ScalarVariable>
		<ScalarVariable name="kick_x3" valueReference="28" description="jump of x3 at kick_time" causality="parameter" variability="fixed" initial="exact">
			<Real start="0" unit="1/s2"/>
		</ScalarVariable>
		<ScalarVariable name="kick_x4" valueReference="29" description="jump of x4 at kick_time" causality="parameter" variability="fixed" initial="exact">
			<Real start="0" unit="1/s3"/>
		</ScalarVariable>
		<ScalarVariable name="kick_x5" valueReference="30" description="jump of x5 at kick_time" causality="parameter" variability="fixed" initial="exact">
			<Real start="0" unit="1/s4"/>
		</ScalarVariable>
		<ScalarVariable name="u" valueReference="31" description="plant input u (x_n' = b*u + d), held over the step; unit 1/s^n" causality="input" variability="continuous">
			<Real start="0"/>
		</ScalarVariable>
		<ScalarVariable name="x1" valueReference="32" description="chain state x1 = d^0x1/dt^0 (0 when i &gt; n)" causality="output" variability="continuous" initial="exact">
			<Real start="2" unit="1"/>
		</ScalarVariable>
		<ScalarVariable name="x2" valueReference="33" description="chain state x2 = d^1x1/dt^1 (0 when i &gt; n)" causality="output" variability="continuous" initial="exact">
			<Real start="1" unit="1/s"/>
		</ScalarVariable>
		<ScalarVariable name="x3" valueReference="34" description="chain state x3 = d^2x1/dt^2 (0 when i &gt; n)" causality="output" variability="continuous" initial="exact">
			<Real start="0" unit="1/s2"/>
		</ScalarVariable>
		<ScalarVariable name="x4" valueReference="35" description="chain state x4 = d^3x1/dt^3 (0 when i &gt; n)" causality="output" variability="continuous" initial="exact">
			<Real start="0" unit="1/s3"/>
		</ScalarVariable>
		<ScalarVariable name="x5" valueReference="36" description="chain state x5 = d^4x1/dt^4 (0 when i &gt; n)" causality="output" variability="continuous" initial="exact">
			<Real start="0" unit="1/s4"/>
		</ScalarVariable>
		<ScalarVariable name="d" valueReference="37" description="disturbance d(t) acting on x_n' (truth); unit 1/s^n" causality="output" variability="continuous" initial="exact">
			<Real start="0"/>
		</ScalarVariable>
	</ModelVariables>
	<ModelStructure>
		<Outputs>
			<Unknown index="33" dependencies=""/>
			<Unknown index="34" dependencies=""/>
			<Unknown index="35" dependencies=""/>
			<Unknown index="36" dependencies=""/>
			<Unknown index="37" dependencies=""/>
			<Unknown index="38" dependencies=""/>
		</Outputs>
	</ModelStructure>
</fmiModelDescription>
