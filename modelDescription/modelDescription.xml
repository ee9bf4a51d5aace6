<?xml version="1.0" encoding="UTF-8"?>
<!--
  MRDamper: FMI 2.0 Co-Simulation model description, written by hand and reviewed like code.
  build.rs reads this file, checks it and generates the value-reference table, the start values
  and the GUID that the FMU binary uses (src/fmi), so the two cannot disagree.
  docs/interface.md, generated from this file, is the users' view of it (names, units, parameters,
  capabilities); the equations are in docs/model.md.

  Value references: FMI 2.0 has one value-reference space per base type. Reals: inputs 0-4,
  outputs 10-24, 30-55 (the bank and the inverse model) and 60-86 (the Bouc-Wen bank and the
  general inverse), plant parameters 100-113, identifier parameters 200-214, 220-249 (the bank)
  and 250-292 (the Bouc-Wen bank), tolerance 300, v_max 301. Integers 1000-1002, Boolean 2000 (kept apart from the Reals as well, for importers that key by
  value reference alone).

  ModelStructure indices are the 1-based positions of the ScalarVariables below:
   1 x          2 xdot        3 v            4 F_measured
   5 F          6 F_hat       7 F_error      8 theta1      9 theta2     10 theta3    11 theta4
  12 sigma0    13 sigma1     14 a0          15 a1         16 z_hat     17 z         18 y
  19 u
  20 c0a       21 c0b        22 k0          23 c1a        24 c1b       25 k1        26 x0
  27 alpha_a   28 alpha_b    29 gamma       30 beta       31 A         32 n         33 eta
  34 identification_enabled  35 identifier_source         36 lambda    37 sample_period
  38 sigma2    39 theta1_start  40 theta2_start  41 theta3_start  42 theta4_start
  43 P0_1      44 P0_2       45 P0_3        46 P0_4       47 sigma1_min  48 kappa_min
  49 covariance_trace_max    50 tolerance   51 excitation_min
  52 identifier_model        53-56 bank_rate_1..4       57 bank_P0   58 bank_covariance_trace_max
  59-78 bank_theta_start_1..20                        79-98 bank_theta_1..20
  99 yield_force            100 post_yield_damping     101 stiffness_hat    102 force_offset
 103 F_hat_v0               104 dF_hat_dv
 105 F_desired   106-111 bw_rate_1..6   112-117 bw_rho_1..6   118 bw_eta   119 bw_selection_time
 120 bw_P0       121 bw_covariance_trace_max   122-144 bw_theta_start_1..23   145 v_max
 146-168 bw_theta_1..23   169 bw_rho   170 bw_selected   171 u_hat   172 d2F_hat_dv2   173 v_inverse
-->
<fmiModelDescription
  fmiVersion="2.0"
  modelName="MRDamper"
  guid="{b3e9d1c4-6a27-4f85-8d0b-93c5e7a41f26}"
  description="Magneto-rheological damper (Spencer et al. 1997 Bouc-Wen model) with online identification (identifier_model: 1 the LuGre model with voltage of Alvarez and Jimenez, IFAC 2002; 2 an observer bank; 3 a Bouc-Wen observer bank with online model selection) and its inverse, v_inverse, the voltage for a desired force"
  version="0.1.0"
  generationTool="mrdamper (hand-written modelDescription.xml, Rust cdylib)"
  generationDateAndTime="2026-12-23T00:00:00Z"
  variableNamingConvention="flat"
  numberOfEventIndicators="0">

  <CoSimulation
    modelIdentifier="MRDamper"
    needsExecutionTool="false"
    canHandleVariableCommunicationStepSize="true"
    canInterpolateInputs="true"
    maxOutputDerivativeOrder="0"
    canRunAsynchronuously="false"
    canBeInstantiatedOnlyOncePerProcess="false"
    canNotUseMemoryManagementFunctions="true"
    canGetAndSetFMUstate="true"
    canSerializeFMUstate="true"
    providesDirectionalDerivative="false"/>

  <UnitDefinitions>
    <Unit name="1">
      <BaseUnit/>
    </Unit>
    <Unit name="s">
      <BaseUnit s="1"/>
    </Unit>
    <Unit name="1/s">
      <BaseUnit s="-1"/>
    </Unit>
    <Unit name="m">
      <BaseUnit m="1"/>
      <DisplayUnit name="cm" factor="100"/>
    </Unit>
    <Unit name="m/s">
      <BaseUnit m="1" s="-1"/>
      <DisplayUnit name="cm/s" factor="100"/>
    </Unit>
    <Unit name="1/m">
      <BaseUnit m="-1"/>
      <DisplayUnit name="1/cm" factor="0.01"/>
    </Unit>
    <Unit name="1/m2">
      <BaseUnit m="-2"/>
      <DisplayUnit name="1/cm2" factor="0.0001"/>
    </Unit>
    <Unit name="V">
      <BaseUnit kg="1" m="2" s="-3" A="-1"/>
    </Unit>
    <Unit name="1/V">
      <BaseUnit kg="-1" m="-2" s="3" A="1"/>
    </Unit>
    <Unit name="N">
      <BaseUnit kg="1" m="1" s="-2"/>
    </Unit>
    <Unit name="N/V">
      <BaseUnit m="-1" s="1" A="1"/>
    </Unit>
    <Unit name="V/N">
      <BaseUnit m="1" s="-1" A="-1"/>
    </Unit>
    <Unit name="N/m">
      <BaseUnit kg="1" s="-2"/>
      <DisplayUnit name="N/cm" factor="0.01"/>
    </Unit>
    <Unit name="N/(m.V)">
      <BaseUnit m="-2" s="1" A="1"/>
      <DisplayUnit name="N/(cm.V)" factor="0.01"/>
    </Unit>
    <Unit name="N.s/m">
      <BaseUnit kg="1" s="-1"/>
      <DisplayUnit name="N.s/cm" factor="0.01"/>
    </Unit>
    <Unit name="N.s/(m.V)">
      <BaseUnit m="-2" s="2" A="1"/>
      <DisplayUnit name="N.s/(cm.V)" factor="0.01"/>
    </Unit>
    <Unit name="N.s/m2">
      <BaseUnit kg="1" m="-1" s="-1"/>
      <DisplayUnit name="N.s/cm2" factor="0.0001"/>
    </Unit>
    <Unit name="N.s/(m2.V)">
      <BaseUnit m="-3" s="2" A="1"/>
      <DisplayUnit name="N.s/(cm2.V)" factor="0.0001"/>
    </Unit>
    <Unit name="1/(m2.V2)">
      <BaseUnit kg="-2" m="-6" s="6" A="2"/>
    </Unit>
    <Unit name="s2/m4">
      <BaseUnit m="-4" s="2"/>
    </Unit>
    <Unit name="s2/(m4.V2)">
      <BaseUnit kg="-2" m="-8" s="8" A="2"/>
    </Unit>
    <Unit name="s2/m2">
      <BaseUnit m="-2" s="2"/>
    </Unit>
    <Unit name="N/V2">
      <BaseUnit kg="-1" m="-3" s="4" A="2"/>
    </Unit>
    <Unit name="N.s/(m.V2)">
      <BaseUnit kg="-1" m="-4" s="5" A="2"/>
      <DisplayUnit name="N.s/(cm.V2)" factor="0.01"/>
    </Unit>
    <Unit name="m/(N.s)">
      <BaseUnit kg="-1" s="1"/>
    </Unit>
  </UnitDefinitions>

  <LogCategories>
    <Category name="logEvents" description="Mode changes (initialization, termination, reset), the effective settings and FMU state operations"/>
    <Category name="logStatusWarning" description="Warnings: negative voltage treated as 0, skipped identifier samples (non-finite F_measured), ignored inputs"/>
    <Category name="logStatusError" description="Errors: rejected arguments and calls, failed steps (always reported to the logger)"/>
    <Category name="logCalls" description="Every FMI function call with its arguments"/>
    <Category name="logAll" description="All of the above"/>
  </LogCategories>

  <DefaultExperiment startTime="0" stopTime="36" stepSize="0.001"/>
  <VendorAnnotations>
    <Tool name="mrdamper">
      <!-- The parameters each output depends on directly at a communication point. FMI 3.0 counts
           parameters among the knowns of <Output> dependencies (a real known left out means a
           partial derivative that is identically zero); FMI 2.0 has no place for them in
           <ModelStructure>. build.rs adds them to the FMI 3.0 <Output> elements after the inputs;
           a test changes each parameter at communication points and checks that exactly these
           outputs change. Outputs not listed depend on no parameter there (the identifier's
           outputs are those of the latest sample). -->
      <OutputParameterDependencies>
        <!-- F = c1(u)*(ydot) + k1*(x - x0), with ydot from Eq. (1b) -->
        <Output name="F" parameters="c0a c0b k0 c1a c1b k1 x0 alpha_a alpha_b"/>
        <!-- the bank's estimates in physical units (the z_hat terms scaled by their rate); before the first sample the start values -->
        <Output name="bank_theta_1" parameters="bank_rate_1 bank_theta_start_1"/>
        <Output name="bank_theta_2" parameters="bank_rate_1 bank_theta_start_2"/>
        <Output name="bank_theta_3" parameters="bank_rate_1 bank_theta_start_3"/>
        <Output name="bank_theta_4" parameters="bank_rate_1 bank_theta_start_4"/>
        <Output name="bank_theta_5" parameters="bank_rate_2 bank_theta_start_5"/>
        <Output name="bank_theta_6" parameters="bank_rate_2 bank_theta_start_6"/>
        <Output name="bank_theta_7" parameters="bank_rate_2 bank_theta_start_7"/>
        <Output name="bank_theta_8" parameters="bank_rate_2 bank_theta_start_8"/>
        <Output name="bank_theta_9" parameters="bank_rate_3 bank_theta_start_9"/>
        <Output name="bank_theta_10" parameters="bank_rate_3 bank_theta_start_10"/>
        <Output name="bank_theta_11" parameters="bank_rate_3 bank_theta_start_11"/>
        <Output name="bank_theta_12" parameters="bank_rate_3 bank_theta_start_12"/>
        <Output name="bank_theta_13" parameters="bank_rate_4 bank_theta_start_13"/>
        <Output name="bank_theta_14" parameters="bank_rate_4 bank_theta_start_14"/>
        <Output name="bank_theta_15" parameters="bank_rate_4 bank_theta_start_15"/>
        <Output name="bank_theta_16" parameters="bank_rate_4 bank_theta_start_16"/>
        <Output name="bank_theta_17" parameters="bank_theta_start_17"/>
        <Output name="bank_theta_18" parameters="bank_theta_start_18"/>
        <Output name="bank_theta_19" parameters="bank_theta_start_19"/>
        <Output name="bank_theta_20" parameters="bank_theta_start_20"/>
        <!-- the steady-sliding values of the paper's model at the latest sample's voltage: its floors and the known sigma2 -->
        <Output name="yield_force" parameters="sigma2 sigma1_min kappa_min"/>
        <Output name="post_yield_damping" parameters="sigma2 sigma1_min kappa_min"/>
        <!-- the inverse model of the bank at the current inputs -->
        <Output name="F_hat_v0" parameters="bank_rate_1 bank_rate_2 bank_rate_3 bank_rate_4"/>
        <Output name="dF_hat_dv" parameters="bank_rate_1 bank_rate_2 bank_rate_3 bank_rate_4"/>
        <!-- the Bouc-Wen bank's estimates in physical units (fixed scales); before the first sample the start values -->
        <Output name="bw_theta_1" parameters="bw_theta_start_1"/>
        <Output name="bw_theta_2" parameters="bw_theta_start_2"/>
        <Output name="bw_theta_3" parameters="bw_theta_start_3"/>
        <Output name="bw_theta_4" parameters="bw_theta_start_4"/>
        <Output name="bw_theta_5" parameters="bw_theta_start_5"/>
        <Output name="bw_theta_6" parameters="bw_theta_start_6"/>
        <Output name="bw_theta_7" parameters="bw_theta_start_7"/>
        <Output name="bw_theta_8" parameters="bw_theta_start_8"/>
        <Output name="bw_theta_9" parameters="bw_theta_start_9"/>
        <Output name="bw_theta_10" parameters="bw_theta_start_10"/>
        <Output name="bw_theta_11" parameters="bw_theta_start_11"/>
        <Output name="bw_theta_12" parameters="bw_theta_start_12"/>
        <Output name="bw_theta_13" parameters="bw_theta_start_13"/>
        <Output name="bw_theta_14" parameters="bw_theta_start_14"/>
        <Output name="bw_theta_15" parameters="bw_theta_start_15"/>
        <Output name="bw_theta_16" parameters="bw_theta_start_16"/>
        <Output name="bw_theta_17" parameters="bw_theta_start_17"/>
        <Output name="bw_theta_18" parameters="bw_theta_start_18"/>
        <Output name="bw_theta_19" parameters="bw_theta_start_19"/>
        <Output name="bw_theta_20" parameters="bw_theta_start_20"/>
        <Output name="bw_theta_21" parameters="bw_theta_start_21"/>
        <Output name="bw_theta_22" parameters="bw_theta_start_22"/>
        <Output name="bw_theta_23" parameters="bw_theta_start_23"/>
        <!-- rho of the reported model -->
        <Output name="bw_rho" parameters="bw_rho_1 bw_rho_2 bw_rho_3 bw_rho_4 bw_rho_5 bw_rho_6"/>
        <!-- the steady-voltage map (the bank's through its rates) inverted over [0, v_max]; the fallback compares F_desired with F or F_measured -->
        <Output name="v_inverse" parameters="c0a c0b k0 c1a c1b k1 x0 alpha_a alpha_b identifier_source bank_rate_1 bank_rate_2 bank_rate_3 bank_rate_4 v_max"/>
      </OutputParameterDependencies>
    </Tool>
  </VendorAnnotations>

  <ModelVariables>
    <!-- Inputs (docs/model.md §4: inside a step x follows xdot; input derivatives of order 1) -->
    <!-- 1 --><ScalarVariable name="x" valueReference="0" causality="input" variability="continuous" description="Relative displacement of the damper ends">
      <Real unit="m" displayUnit="cm" start="0"/>
    </ScalarVariable>
    <!-- 2 --><ScalarVariable name="xdot" valueReference="1" causality="input" variability="continuous" description="Relative velocity of the damper ends">
      <Real unit="m/s" displayUnit="cm/s" start="0"/>
    </ScalarVariable>
    <!-- 3 --><ScalarVariable name="v" valueReference="2" causality="input" variability="continuous" description="Command voltage (negative values are treated as 0)">
      <Real unit="V" start="0"/>
    </ScalarVariable>
    <!-- 4 --><ScalarVariable name="F_measured" valueReference="3" causality="input" variability="continuous" description="Measured force; drives the identifier when identifier_source = 2 (a non-finite value is a dropout: the sample is skipped)">
      <Real unit="N" start="0"/>
    </ScalarVariable>

    <!-- Outputs -->
    <!-- 5 --><ScalarVariable name="F" valueReference="10" causality="output" variability="continuous" description="Plant force, Eq. (1c), with the current inputs">
      <Real unit="N"/>
    </ScalarVariable>
    <!-- 6 --><ScalarVariable name="F_hat" valueReference="11" causality="output" variability="continuous" description="Identified force (the paper's LuGre model or the observer bank, by identifier_model): a-priori prediction at the latest identifier sample">
      <Real unit="N"/>
    </ScalarVariable>
    <!-- 7 --><ScalarVariable name="F_error" valueReference="12" causality="output" variability="continuous" description="Identifier target force minus F_hat at the latest sample">
      <Real unit="N"/>
    </ScalarVariable>
    <!-- 8 --><ScalarVariable name="theta1" valueReference="13" causality="output" variability="continuous" description="Paper identifier: estimate of theta1 = sigma0, Eq. (7) (stays at theta1_start with identifier_model = 2)">
      <Real unit="N/(m.V)" displayUnit="N/(cm.V)"/>
    </ScalarVariable>
    <!-- 9 --><ScalarVariable name="theta2" valueReference="14" causality="output" variability="continuous" description="Paper identifier: estimate of theta2 = sigma0*sigma1*a0, Eq. (7) (stays at theta2_start with identifier_model = 2)">
      <Real unit="N.s/m2" displayUnit="N.s/cm2"/>
    </ScalarVariable>
    <!-- 10 --><ScalarVariable name="theta3" valueReference="15" causality="output" variability="continuous" description="Paper identifier: estimate of theta3 = sigma0*sigma1*a0*a1, Eq. (7) (stays at theta3_start with identifier_model = 2)">
      <Real unit="N.s/(m2.V)" displayUnit="N.s/(cm2.V)"/>
    </ScalarVariable>
    <!-- 11 --><ScalarVariable name="theta4" valueReference="16" causality="output" variability="continuous" description="Paper identifier: estimate of theta4 = sigma1 + sigma2, Eq. (7) (stays at theta4_start with identifier_model = 2)">
      <Real unit="N.s/m" displayUnit="N.s/cm"/>
    </ScalarVariable>
    <!-- 12 --><ScalarVariable name="sigma0" valueReference="17" causality="output" variability="continuous" description="Recovered LuGre sigma0 = theta1, Eq. (17)">
      <Real unit="N/(m.V)" displayUnit="N/(cm.V)"/>
    </ScalarVariable>
    <!-- 13 --><ScalarVariable name="sigma1" valueReference="18" causality="output" variability="continuous" description="Recovered LuGre sigma1 = theta4 - sigma2, Eq. (17a), as identified: not clamped, so negative while theta4 &lt; sigma2 (the observer itself uses sigma1_hat = max(sigma1, sigma1_min))">
      <Real unit="N.s/m" displayUnit="N.s/cm"/>
    </ScalarVariable>
    <!-- 14 --><ScalarVariable name="a0" valueReference="19" causality="output" variability="continuous" description="Recovered LuGre a0 = theta2/(theta1*sigma1), Eq. (17b); holds its last valid value when the denominator vanishes">
      <Real unit="V/N"/>
    </ScalarVariable>
    <!-- 15 --><ScalarVariable name="a1" valueReference="20" causality="output" variability="continuous" description="Recovered LuGre a1 = theta3/theta2, Eq. (17c); holds its last valid value when theta2 vanishes">
      <Real unit="1/V"/>
    </ScalarVariable>
    <!-- 16 --><ScalarVariable name="z_hat" valueReference="21" causality="output" variability="continuous" description="Observer state z_hat of the paper's LuGre identifier, Eq. (12) (stays 0 with identifier_model = 2)">
      <Real unit="m" displayUnit="cm"/>
    </ScalarVariable>
    <!-- 17 --><ScalarVariable name="z" valueReference="22" causality="output" variability="continuous" description="Plant state: Bouc-Wen evolutionary variable z, Eq. (1b)">
      <Real unit="m" displayUnit="cm"/>
    </ScalarVariable>
    <!-- 18 --><ScalarVariable name="y" valueReference="23" causality="output" variability="continuous" description="Plant state: internal displacement y, Eq. (1a)">
      <Real unit="m" displayUnit="cm"/>
    </ScalarVariable>
    <!-- 19 --><ScalarVariable name="u" valueReference="24" causality="output" variability="continuous" description="Plant state: filtered voltage u, Eq. (3)">
      <Real unit="V"/>
    </ScalarVariable>

    <!-- Plant parameters, Eqs. (1)-(3): the alvarez2002 set of docs/model.md §1, SI units -->
    <!-- 20 --><ScalarVariable name="c0a" valueReference="100" causality="parameter" variability="fixed" initial="exact" description="Voltage-independent part of the viscous damping c0 = c0a + c0b*u, Eq. (2b)">
      <Real unit="N.s/m" displayUnit="N.s/cm" min="0" start="2020"/>
    </ScalarVariable>
    <!-- 21 --><ScalarVariable name="c0b" valueReference="101" causality="parameter" variability="fixed" initial="exact" description="Voltage slope of the viscous damping c0, Eq. (2b)">
      <Real unit="N.s/(m.V)" displayUnit="N.s/(cm.V)" min="0" start="268"/>
    </ScalarVariable>
    <!-- 22 --><ScalarVariable name="k0" valueReference="102" causality="parameter" variability="fixed" initial="exact" description="Stiffness in series with the Bouc-Wen element, Eq. (1a)">
      <Real unit="N/m" displayUnit="N/cm" min="0" start="1500"/>
    </ScalarVariable>
    <!-- 23 --><ScalarVariable name="c1a" valueReference="103" causality="parameter" variability="fixed" initial="exact" description="Voltage-independent part of the damping c1 = c1a + c1b*u, Eq. (2c)">
      <Real unit="N.s/m" displayUnit="N.s/cm" min="0" start="35000"/>
    </ScalarVariable>
    <!-- 24 --><ScalarVariable name="c1b" valueReference="104" causality="parameter" variability="fixed" initial="exact" description="Voltage slope of the damping c1, Eq. (2c)">
      <Real unit="N.s/(m.V)" displayUnit="N.s/(cm.V)" min="0" start="7070"/>
    </ScalarVariable>
    <!-- 25 --><ScalarVariable name="k1" valueReference="105" causality="parameter" variability="fixed" initial="exact" description="Accumulator stiffness, Eq. (1c)">
      <Real unit="N/m" displayUnit="N/cm" min="0" start="0"/>
    </ScalarVariable>
    <!-- 26 --><ScalarVariable name="x0" valueReference="106" causality="parameter" variability="fixed" initial="exact" description="Initial displacement of the accumulator spring, Eq. (1c)">
      <Real unit="m" displayUnit="cm" start="0"/>
    </ScalarVariable>
    <!-- 27 --><ScalarVariable name="alpha_a" valueReference="107" causality="parameter" variability="fixed" initial="exact" description="Voltage-independent part of alpha = alpha_a + alpha_b*u, Eq. (2a)">
      <Real unit="N/m" displayUnit="N/cm" min="0" start="4490"/>
    </ScalarVariable>
    <!-- 28 --><ScalarVariable name="alpha_b" valueReference="108" causality="parameter" variability="fixed" initial="exact" description="Voltage slope of alpha, Eq. (2a)">
      <Real unit="N/(m.V)" displayUnit="N/(cm.V)" min="0" start="63800"/>
    </ScalarVariable>
    <!-- 29 --><ScalarVariable name="gamma" valueReference="109" causality="parameter" variability="fixed" initial="exact" description="Bouc-Wen shape parameter, Eq. (1b), in m^-n (the unit 1/m2 holds for n = 2); > 0">
      <Real unit="1/m2" displayUnit="1/cm2" start="393000"/>
    </ScalarVariable>
    <!-- 30 --><ScalarVariable name="beta" valueReference="110" causality="parameter" variability="fixed" initial="exact" description="Bouc-Wen shape parameter, Eq. (1b), in m^-n (the unit 1/m2 holds for n = 2); -gamma &lt; beta &lt;= gamma">
      <Real unit="1/m2" displayUnit="1/cm2" start="393000"/>
    </ScalarVariable>
    <!-- 31 --><ScalarVariable name="A" valueReference="111" causality="parameter" variability="fixed" initial="exact" description="Bouc-Wen gain, Eq. (1b); > 0">
      <Real unit="1" start="47.2"/>
    </ScalarVariable>
    <!-- 32 --><ScalarVariable name="n" valueReference="112" causality="parameter" variability="fixed" initial="exact" description="Bouc-Wen exponent, Eq. (1b); in [1, 20]">
      <Real unit="1" min="1" max="20" start="2"/>
    </ScalarVariable>
    <!-- 33 --><ScalarVariable name="eta" valueReference="113" causality="parameter" variability="fixed" initial="exact" description="Bandwidth of the first-order voltage filter, Eq. (3); > 0">
      <Real unit="1/s" start="251"/>
    </ScalarVariable>

    <!-- Identifier settings, docs/model.md §3 -->
    <!-- 34 --><ScalarVariable name="identification_enabled" valueReference="2000" causality="parameter" variability="tunable" initial="exact" description="false freezes theta (the observer and F_hat keep running); tunable during the run">
      <Boolean start="true"/>
    </ScalarVariable>
    <!-- 35 --><ScalarVariable name="identifier_source" valueReference="1000" causality="parameter" variability="fixed" initial="exact" description="Force the identifier fits: 1 = plant model force F, 2 = the F_measured input">
      <Integer min="1" max="2" start="1"/>
    </ScalarVariable>
    <!-- 36 --><ScalarVariable name="lambda" valueReference="200" causality="parameter" variability="tunable" initial="exact" description="RLS forgetting factor, 0 &lt; lambda &lt;= 1; tunable during the run">
      <Real unit="1" max="1" start="0.999"/>
    </ScalarVariable>
    <!-- 37 --><ScalarVariable name="sample_period" valueReference="201" causality="parameter" variability="fixed" initial="exact" description="Identifier sample period Ts (samples at startTime + k*Ts); > 0">
      <Real unit="s" start="0.001"/>
    </ScalarVariable>
    <!-- 38 --><ScalarVariable name="sigma2" valueReference="202" causality="parameter" variability="fixed" initial="exact" description="The known LuGre sigma2 (viscous coefficient), Eq. (17a); >= 0">
      <Real unit="N.s/m" displayUnit="N.s/cm" min="0" start="2060"/>
    </ScalarVariable>
    <!-- 39 --><ScalarVariable name="theta1_start" valueReference="203" causality="parameter" variability="fixed" initial="exact" description="Initial estimate of theta1">
      <Real unit="N/(m.V)" displayUnit="N/(cm.V)" start="0"/>
    </ScalarVariable>
    <!-- 40 --><ScalarVariable name="theta2_start" valueReference="204" causality="parameter" variability="fixed" initial="exact" description="Initial estimate of theta2">
      <Real unit="N.s/m2" displayUnit="N.s/cm2" start="0"/>
    </ScalarVariable>
    <!-- 41 --><ScalarVariable name="theta3_start" valueReference="205" causality="parameter" variability="fixed" initial="exact" description="Initial estimate of theta3">
      <Real unit="N.s/(m2.V)" displayUnit="N.s/(cm2.V)" start="0"/>
    </ScalarVariable>
    <!-- 42 --><ScalarVariable name="theta4_start" valueReference="206" causality="parameter" variability="fixed" initial="exact" description="Initial estimate of theta4">
      <Real unit="N.s/m" displayUnit="N.s/cm" start="0"/>
    </ScalarVariable>
    <!-- 43 --><ScalarVariable name="P0_1" valueReference="207" causality="parameter" variability="fixed" initial="exact" description="Initial RLS covariance, diagonal entry 1 (regressor z_hat*v); > 0">
      <Real unit="1/(m2.V2)" start="1e10"/>
    </ScalarVariable>
    <!-- 44 --><ScalarVariable name="P0_2" valueReference="208" causality="parameter" variability="fixed" initial="exact" description="Initial RLS covariance, diagonal entry 2 (regressor -|xdot|*z_hat); > 0">
      <Real unit="s2/m4" start="1e14"/>
    </ScalarVariable>
    <!-- 45 --><ScalarVariable name="P0_3" valueReference="209" causality="parameter" variability="fixed" initial="exact" description="Initial RLS covariance, diagonal entry 3 (regressor -|xdot|*z_hat*v); > 0">
      <Real unit="s2/(m4.V2)" start="1e14"/>
    </ScalarVariable>
    <!-- 46 --><ScalarVariable name="P0_4" valueReference="210" causality="parameter" variability="fixed" initial="exact" description="Initial RLS covariance, diagonal entry 4 (regressor xdot); > 0">
      <Real unit="s2/m2" start="1e10"/>
    </ScalarVariable>
    <!-- 47 --><ScalarVariable name="sigma1_min" valueReference="211" causality="parameter" variability="fixed" initial="exact" description="Lower bound of sigma1_hat = max(theta4 - sigma2, sigma1_min), the sigma1 the observer uses (the output sigma1 is the unclamped Eq. 17a value); > 0">
      <Real unit="N.s/m" displayUnit="N.s/cm" start="100"/>
    </ScalarVariable>
    <!-- 48 --><ScalarVariable name="kappa_min" valueReference="212" causality="parameter" variability="fixed" initial="exact" description="Lower bound of the observer rate kappa (0 gives the paper's algorithm); >= 0">
      <Real unit="1/m" displayUnit="1/cm" min="0" start="4000"/>
    </ScalarVariable>
    <!-- 49 --><ScalarVariable name="covariance_trace_max" valueReference="213" causality="parameter" variability="fixed" initial="exact" description="Bound on the trace of the normalized covariance P0^(-1/2)*P*P0^(-1/2); > 0">
      <Real unit="1" start="1e4"/>
    </ScalarVariable>
    <!-- 50 --><ScalarVariable name="tolerance" valueReference="300" causality="parameter" variability="fixed" initial="exact" description="Relative tolerance of the plant integrator, in [1e-14, 1e-2] (a tighter tolerance given to fmi2SetupExperiment is used instead)">
      <Real unit="1" min="1e-14" max="0.01" start="1e-6"/>
    </ScalarVariable>
    <!-- 51 --><ScalarVariable name="excitation_min" valueReference="214" causality="parameter" variability="fixed" initial="exact" description="Dead zone of the identifier: a sample whose normalized excitation U'*diag(P0)*U is below this leaves theta and P untouched (prevents covariance wind-up without excitation); 0 switches it off; >= 0">
      <Real unit="1" min="0" start="1"/>
    </ScalarVariable>
    <!-- Observer-bank identifier (docs/model.md §7) and the inverse model -->
    <!-- 52 --><ScalarVariable name="identifier_model" valueReference="1001" causality="parameter" variability="fixed" initial="exact" description="Identified model: 1 = the paper's LuGre identifier (Eqs. 5-17), 2 = the observer bank (four fixed-rate observers, 20-term regressor, scaled RLS), 3 = the Bouc-Wen bank with online model selection (six models of six Bouc-Wen observers driven by xdot - rho*(F_hat - f0), 23-term regressor in the filtered voltage u_hat)">
      <Integer min="1" max="3" start="1"/>
    </ScalarVariable>
    <!-- 53 --><ScalarVariable name="bank_rate_1" valueReference="220" causality="parameter" variability="fixed" initial="exact" description="Fixed rate kappa_1 of observer 1 of the bank: dz_hat_1/dt = xdot - kappa_1*|xdot|*z_hat_1; > 0">
      <Real unit="1/m" displayUnit="1/cm" start="3000"/>
    </ScalarVariable>
    <!-- 54 --><ScalarVariable name="bank_rate_2" valueReference="221" causality="parameter" variability="fixed" initial="exact" description="Fixed rate kappa_2 of observer 2 of the bank: dz_hat_2/dt = xdot - kappa_2*|xdot|*z_hat_2; > 0">
      <Real unit="1/m" displayUnit="1/cm" start="10000"/>
    </ScalarVariable>
    <!-- 55 --><ScalarVariable name="bank_rate_3" valueReference="222" causality="parameter" variability="fixed" initial="exact" description="Fixed rate kappa_3 of observer 3 of the bank: dz_hat_3/dt = xdot - kappa_3*|xdot|*z_hat_3; > 0">
      <Real unit="1/m" displayUnit="1/cm" start="30000"/>
    </ScalarVariable>
    <!-- 56 --><ScalarVariable name="bank_rate_4" valueReference="223" causality="parameter" variability="fixed" initial="exact" description="Fixed rate kappa_4 of observer 4 of the bank: dz_hat_4/dt = xdot - kappa_4*|xdot|*z_hat_4; > 0">
      <Real unit="1/m" displayUnit="1/cm" start="100000"/>
    </ScalarVariable>
    <!-- 57 --><ScalarVariable name="bank_P0" valueReference="224" causality="parameter" variability="fixed" initial="exact" description="Initial covariance of the bank: P(0) = bank_P0*I on the scaled theta; > 0">
      <Real unit="1" start="100"/>
    </ScalarVariable>
    <!-- 58 --><ScalarVariable name="bank_covariance_trace_max" valueReference="225" causality="parameter" variability="fixed" initial="exact" description="Bound on the trace of the bank's covariance (scaled theta); P is scaled down when it is exceeded; > 0">
      <Real unit="1" start="1e6"/>
    </ScalarVariable>
    <!-- 59 --><ScalarVariable name="bank_theta_start_1" valueReference="230" causality="parameter" variability="fixed" initial="exact" description="Initial estimate of bank_theta_1 (coefficient of z_hat_1), e.g. a model identified before">
      <Real unit="N/m" displayUnit="N/cm" start="0"/>
    </ScalarVariable>
    <!-- 60 --><ScalarVariable name="bank_theta_start_2" valueReference="231" causality="parameter" variability="fixed" initial="exact" description="Initial estimate of bank_theta_2 (coefficient of z_hat_1*v), e.g. a model identified before">
      <Real unit="N/(m.V)" displayUnit="N/(cm.V)" start="0"/>
    </ScalarVariable>
    <!-- 61 --><ScalarVariable name="bank_theta_start_3" valueReference="232" causality="parameter" variability="fixed" initial="exact" description="Initial estimate of bank_theta_3 (coefficient of -|xdot|*z_hat_1), e.g. a model identified before">
      <Real unit="N.s/m2" displayUnit="N.s/cm2" start="0"/>
    </ScalarVariable>
    <!-- 62 --><ScalarVariable name="bank_theta_start_4" valueReference="233" causality="parameter" variability="fixed" initial="exact" description="Initial estimate of bank_theta_4 (coefficient of -|xdot|*z_hat_1*v), e.g. a model identified before">
      <Real unit="N.s/(m2.V)" displayUnit="N.s/(cm2.V)" start="0"/>
    </ScalarVariable>
    <!-- 63 --><ScalarVariable name="bank_theta_start_5" valueReference="234" causality="parameter" variability="fixed" initial="exact" description="Initial estimate of bank_theta_5 (coefficient of z_hat_2), e.g. a model identified before">
      <Real unit="N/m" displayUnit="N/cm" start="0"/>
    </ScalarVariable>
    <!-- 64 --><ScalarVariable name="bank_theta_start_6" valueReference="235" causality="parameter" variability="fixed" initial="exact" description="Initial estimate of bank_theta_6 (coefficient of z_hat_2*v), e.g. a model identified before">
      <Real unit="N/(m.V)" displayUnit="N/(cm.V)" start="0"/>
    </ScalarVariable>
    <!-- 65 --><ScalarVariable name="bank_theta_start_7" valueReference="236" causality="parameter" variability="fixed" initial="exact" description="Initial estimate of bank_theta_7 (coefficient of -|xdot|*z_hat_2), e.g. a model identified before">
      <Real unit="N.s/m2" displayUnit="N.s/cm2" start="0"/>
    </ScalarVariable>
    <!-- 66 --><ScalarVariable name="bank_theta_start_8" valueReference="237" causality="parameter" variability="fixed" initial="exact" description="Initial estimate of bank_theta_8 (coefficient of -|xdot|*z_hat_2*v), e.g. a model identified before">
      <Real unit="N.s/(m2.V)" displayUnit="N.s/(cm2.V)" start="0"/>
    </ScalarVariable>
    <!-- 67 --><ScalarVariable name="bank_theta_start_9" valueReference="238" causality="parameter" variability="fixed" initial="exact" description="Initial estimate of bank_theta_9 (coefficient of z_hat_3), e.g. a model identified before">
      <Real unit="N/m" displayUnit="N/cm" start="0"/>
    </ScalarVariable>
    <!-- 68 --><ScalarVariable name="bank_theta_start_10" valueReference="239" causality="parameter" variability="fixed" initial="exact" description="Initial estimate of bank_theta_10 (coefficient of z_hat_3*v), e.g. a model identified before">
      <Real unit="N/(m.V)" displayUnit="N/(cm.V)" start="0"/>
    </ScalarVariable>
    <!-- 69 --><ScalarVariable name="bank_theta_start_11" valueReference="240" causality="parameter" variability="fixed" initial="exact" description="Initial estimate of bank_theta_11 (coefficient of -|xdot|*z_hat_3), e.g. a model identified before">
      <Real unit="N.s/m2" displayUnit="N.s/cm2" start="0"/>
    </ScalarVariable>
    <!-- 70 --><ScalarVariable name="bank_theta_start_12" valueReference="241" causality="parameter" variability="fixed" initial="exact" description="Initial estimate of bank_theta_12 (coefficient of -|xdot|*z_hat_3*v), e.g. a model identified before">
      <Real unit="N.s/(m2.V)" displayUnit="N.s/(cm2.V)" start="0"/>
    </ScalarVariable>
    <!-- 71 --><ScalarVariable name="bank_theta_start_13" valueReference="242" causality="parameter" variability="fixed" initial="exact" description="Initial estimate of bank_theta_13 (coefficient of z_hat_4), e.g. a model identified before">
      <Real unit="N/m" displayUnit="N/cm" start="0"/>
    </ScalarVariable>
    <!-- 72 --><ScalarVariable name="bank_theta_start_14" valueReference="243" causality="parameter" variability="fixed" initial="exact" description="Initial estimate of bank_theta_14 (coefficient of z_hat_4*v), e.g. a model identified before">
      <Real unit="N/(m.V)" displayUnit="N/(cm.V)" start="0"/>
    </ScalarVariable>
    <!-- 73 --><ScalarVariable name="bank_theta_start_15" valueReference="244" causality="parameter" variability="fixed" initial="exact" description="Initial estimate of bank_theta_15 (coefficient of -|xdot|*z_hat_4), e.g. a model identified before">
      <Real unit="N.s/m2" displayUnit="N.s/cm2" start="0"/>
    </ScalarVariable>
    <!-- 74 --><ScalarVariable name="bank_theta_start_16" valueReference="245" causality="parameter" variability="fixed" initial="exact" description="Initial estimate of bank_theta_16 (coefficient of -|xdot|*z_hat_4*v), e.g. a model identified before">
      <Real unit="N.s/(m2.V)" displayUnit="N.s/(cm2.V)" start="0"/>
    </ScalarVariable>
    <!-- 75 --><ScalarVariable name="bank_theta_start_17" valueReference="246" causality="parameter" variability="fixed" initial="exact" description="Initial estimate of bank_theta_17 (coefficient of xdot), e.g. a model identified before">
      <Real unit="N.s/m" displayUnit="N.s/cm" start="0"/>
    </ScalarVariable>
    <!-- 76 --><ScalarVariable name="bank_theta_start_18" valueReference="247" causality="parameter" variability="fixed" initial="exact" description="Initial estimate of bank_theta_18 (coefficient of xdot*v), e.g. a model identified before">
      <Real unit="N.s/(m.V)" displayUnit="N.s/(cm.V)" start="0"/>
    </ScalarVariable>
    <!-- 77 --><ScalarVariable name="bank_theta_start_19" valueReference="248" causality="parameter" variability="fixed" initial="exact" description="Initial estimate of bank_theta_19 (coefficient of x), e.g. a model identified before">
      <Real unit="N/m" displayUnit="N/cm" start="0"/>
    </ScalarVariable>
    <!-- 78 --><ScalarVariable name="bank_theta_start_20" valueReference="249" causality="parameter" variability="fixed" initial="exact" description="Initial estimate of bank_theta_20 (coefficient of 1), e.g. a model identified before">
      <Real unit="N" start="0"/>
    </ScalarVariable>
    <!-- 79 --><ScalarVariable name="bank_theta_1" valueReference="30" causality="output" variability="continuous" description="Observer bank: estimate of the coefficient of z_hat_1 (0 with identifier_model = 1)">
      <Real unit="N/m" displayUnit="N/cm"/>
    </ScalarVariable>
    <!-- 80 --><ScalarVariable name="bank_theta_2" valueReference="31" causality="output" variability="continuous" description="Observer bank: estimate of the coefficient of z_hat_1*v (0 with identifier_model = 1)">
      <Real unit="N/(m.V)" displayUnit="N/(cm.V)"/>
    </ScalarVariable>
    <!-- 81 --><ScalarVariable name="bank_theta_3" valueReference="32" causality="output" variability="continuous" description="Observer bank: estimate of the coefficient of -|xdot|*z_hat_1 (0 with identifier_model = 1)">
      <Real unit="N.s/m2" displayUnit="N.s/cm2"/>
    </ScalarVariable>
    <!-- 82 --><ScalarVariable name="bank_theta_4" valueReference="33" causality="output" variability="continuous" description="Observer bank: estimate of the coefficient of -|xdot|*z_hat_1*v (0 with identifier_model = 1)">
      <Real unit="N.s/(m2.V)" displayUnit="N.s/(cm2.V)"/>
    </ScalarVariable>
    <!-- 83 --><ScalarVariable name="bank_theta_5" valueReference="34" causality="output" variability="continuous" description="Observer bank: estimate of the coefficient of z_hat_2 (0 with identifier_model = 1)">
      <Real unit="N/m" displayUnit="N/cm"/>
    </ScalarVariable>
    <!-- 84 --><ScalarVariable name="bank_theta_6" valueReference="35" causality="output" variability="continuous" description="Observer bank: estimate of the coefficient of z_hat_2*v (0 with identifier_model = 1)">
      <Real unit="N/(m.V)" displayUnit="N/(cm.V)"/>
    </ScalarVariable>
    <!-- 85 --><ScalarVariable name="bank_theta_7" valueReference="36" causality="output" variability="continuous" description="Observer bank: estimate of the coefficient of -|xdot|*z_hat_2 (0 with identifier_model = 1)">
      <Real unit="N.s/m2" displayUnit="N.s/cm2"/>
    </ScalarVariable>
    <!-- 86 --><ScalarVariable name="bank_theta_8" valueReference="37" causality="output" variability="continuous" description="Observer bank: estimate of the coefficient of -|xdot|*z_hat_2*v (0 with identifier_model = 1)">
      <Real unit="N.s/(m2.V)" displayUnit="N.s/(cm2.V)"/>
    </ScalarVariable>
    <!-- 87 --><ScalarVariable name="bank_theta_9" valueReference="38" causality="output" variability="continuous" description="Observer bank: estimate of the coefficient of z_hat_3 (0 with identifier_model = 1)">
      <Real unit="N/m" displayUnit="N/cm"/>
    </ScalarVariable>
    <!-- 88 --><ScalarVariable name="bank_theta_10" valueReference="39" causality="output" variability="continuous" description="Observer bank: estimate of the coefficient of z_hat_3*v (0 with identifier_model = 1)">
      <Real unit="N/(m.V)" displayUnit="N/(cm.V)"/>
    </ScalarVariable>
    <!-- 89 --><ScalarVariable name="bank_theta_11" valueReference="40" causality="output" variability="continuous" description="Observer bank: estimate of the coefficient of -|xdot|*z_hat_3 (0 with identifier_model = 1)">
      <Real unit="N.s/m2" displayUnit="N.s/cm2"/>
    </ScalarVariable>
    <!-- 90 --><ScalarVariable name="bank_theta_12" valueReference="41" causality="output" variability="continuous" description="Observer bank: estimate of the coefficient of -|xdot|*z_hat_3*v (0 with identifier_model = 1)">
      <Real unit="N.s/(m2.V)" displayUnit="N.s/(cm2.V)"/>
    </ScalarVariable>
    <!-- 91 --><ScalarVariable name="bank_theta_13" valueReference="42" causality="output" variability="continuous" description="Observer bank: estimate of the coefficient of z_hat_4 (0 with identifier_model = 1)">
      <Real unit="N/m" displayUnit="N/cm"/>
    </ScalarVariable>
    <!-- 92 --><ScalarVariable name="bank_theta_14" valueReference="43" causality="output" variability="continuous" description="Observer bank: estimate of the coefficient of z_hat_4*v (0 with identifier_model = 1)">
      <Real unit="N/(m.V)" displayUnit="N/(cm.V)"/>
    </ScalarVariable>
    <!-- 93 --><ScalarVariable name="bank_theta_15" valueReference="44" causality="output" variability="continuous" description="Observer bank: estimate of the coefficient of -|xdot|*z_hat_4 (0 with identifier_model = 1)">
      <Real unit="N.s/m2" displayUnit="N.s/cm2"/>
    </ScalarVariable>
    <!-- 94 --><ScalarVariable name="bank_theta_16" valueReference="45" causality="output" variability="continuous" description="Observer bank: estimate of the coefficient of -|xdot|*z_hat_4*v (0 with identifier_model = 1)">
      <Real unit="N.s/(m2.V)" displayUnit="N.s/(cm2.V)"/>
    </ScalarVariable>
    <!-- 95 --><ScalarVariable name="bank_theta_17" valueReference="46" causality="output" variability="continuous" description="Observer bank: estimate of the coefficient of xdot (0 with identifier_model = 1)">
      <Real unit="N.s/m" displayUnit="N.s/cm"/>
    </ScalarVariable>
    <!-- 96 --><ScalarVariable name="bank_theta_18" valueReference="47" causality="output" variability="continuous" description="Observer bank: estimate of the coefficient of xdot*v (0 with identifier_model = 1)">
      <Real unit="N.s/(m.V)" displayUnit="N.s/(cm.V)"/>
    </ScalarVariable>
    <!-- 97 --><ScalarVariable name="bank_theta_19" valueReference="48" causality="output" variability="continuous" description="Observer bank: estimate of the coefficient of x (0 with identifier_model = 1)">
      <Real unit="N/m" displayUnit="N/cm"/>
    </ScalarVariable>
    <!-- 98 --><ScalarVariable name="bank_theta_20" valueReference="49" causality="output" variability="continuous" description="Observer bank: estimate of the coefficient of 1 (0 with identifier_model = 1)">
      <Real unit="N"/>
    </ScalarVariable>
    <!-- 99 --><ScalarVariable name="yield_force" valueReference="50" causality="output" variability="continuous" description="Steady-sliding yield force of the identified model at the latest sample's voltage: sum_j (theta_zj + theta_zvj*v)/kappa_j (bank), theta1*v/kappa(v) (paper); 0 before the first sample">
      <Real unit="N"/>
    </ScalarVariable>
    <!-- 100 --><ScalarVariable name="post_yield_damping" valueReference="51" causality="output" variability="continuous" description="Steady-sliding (post-yield) damping of the identified model at the latest sample's voltage: theta_xd + theta_xdv*v - sum_j (theta_azj + theta_azvj*v)/kappa_j (bank), theta4 - (theta2 + theta3*v)/kappa(v) = theta4 - sigma1_hat unless kappa is at kappa_min (paper); 0 before the first sample">
      <Real unit="N.s/m" displayUnit="N.s/cm"/>
    </ScalarVariable>
    <!-- 101 --><ScalarVariable name="stiffness_hat" valueReference="52" causality="output" variability="continuous" description="Identified stiffness k = theta_x of the bank at the latest sample (0 for the paper's model and before the first sample)">
      <Real unit="N/m" displayUnit="N/cm"/>
    </ScalarVariable>
    <!-- 102 --><ScalarVariable name="force_offset" valueReference="53" causality="output" variability="continuous" description="Identified force offset f0 = theta_1 of the bank at the latest sample (0 for the paper's model and before the first sample)">
      <Real unit="N"/>
    </ScalarVariable>
    <!-- 103 --><ScalarVariable name="F_hat_v0" valueReference="54" causality="output" variability="continuous" description="Inverse model: identified force at v = 0 for the current inputs x, xdot, the observer state(s) now and the latest estimate; the next sample predicts F_hat = F_hat_v0 + dF_hat_dv*v">
      <Real unit="N"/>
    </ScalarVariable>
    <!-- 104 --><ScalarVariable name="dF_hat_dv" valueReference="55" causality="output" variability="continuous" description="Inverse model: derivative of the identified force with respect to v at the same point">
      <Real unit="N/V"/>
    </ScalarVariable>
    <!-- The Bouc-Wen bank with multiple models (docs/model.md §8) and the general inverse -->
    <!-- 105 --><ScalarVariable name="F_desired" valueReference="4" causality="input" variability="continuous" description="The force a semi-active controller wants; only v_inverse uses it (F, F_hat and the identifier never depend on it)">
      <Real unit="N" start="0"/>
    </ScalarVariable>
    <!-- 106 --><ScalarVariable name="bw_rate_1" valueReference="250" causality="parameter" variability="fixed" initial="exact" description="Bouc-Wen bank: fixed rate r_1 of observer 1 of every model, dw_1/dt = r_1*d*(1 - w_1^2) towards saturation (docs/model.md §8); &gt; 0">
      <Real unit="1/m" displayUnit="1/cm" start="2000"/>
    </ScalarVariable>
    <!-- 107 --><ScalarVariable name="bw_rate_2" valueReference="251" causality="parameter" variability="fixed" initial="exact" description="Bouc-Wen bank: fixed rate r_2 of observer 2 of every model, dw_2/dt = r_2*d*(1 - w_2^2) towards saturation (docs/model.md §8); &gt; 0">
      <Real unit="1/m" displayUnit="1/cm" start="5000"/>
    </ScalarVariable>
    <!-- 108 --><ScalarVariable name="bw_rate_3" valueReference="252" causality="parameter" variability="fixed" initial="exact" description="Bouc-Wen bank: fixed rate r_3 of observer 3 of every model, dw_3/dt = r_3*d*(1 - w_3^2) towards saturation (docs/model.md §8); &gt; 0">
      <Real unit="1/m" displayUnit="1/cm" start="10000"/>
    </ScalarVariable>
    <!-- 109 --><ScalarVariable name="bw_rate_4" valueReference="253" causality="parameter" variability="fixed" initial="exact" description="Bouc-Wen bank: fixed rate r_4 of observer 4 of every model, dw_4/dt = r_4*d*(1 - w_4^2) towards saturation (docs/model.md §8); &gt; 0">
      <Real unit="1/m" displayUnit="1/cm" start="20000"/>
    </ScalarVariable>
    <!-- 110 --><ScalarVariable name="bw_rate_5" valueReference="254" causality="parameter" variability="fixed" initial="exact" description="Bouc-Wen bank: fixed rate r_5 of observer 5 of every model, dw_5/dt = r_5*d*(1 - w_5^2) towards saturation (docs/model.md §8); &gt; 0">
      <Real unit="1/m" displayUnit="1/cm" start="50000"/>
    </ScalarVariable>
    <!-- 111 --><ScalarVariable name="bw_rate_6" valueReference="255" causality="parameter" variability="fixed" initial="exact" description="Bouc-Wen bank: fixed rate r_6 of observer 6 of every model, dw_6/dt = r_6*d*(1 - w_6^2) towards saturation (docs/model.md §8); &gt; 0">
      <Real unit="1/m" displayUnit="1/cm" start="100000"/>
    </ScalarVariable>
    <!-- 112 --><ScalarVariable name="bw_rho_1" valueReference="256" causality="parameter" variability="fixed" initial="exact" description="Bouc-Wen bank: fixed rho of model 1 (about 1/c1), its observers' drive d = xdot - rho*(F_hat - f0); &gt; 0">
      <Real unit="m/(N.s)" start="1.5e-5"/>
    </ScalarVariable>
    <!-- 113 --><ScalarVariable name="bw_rho_2" valueReference="257" causality="parameter" variability="fixed" initial="exact" description="Bouc-Wen bank: fixed rho of model 2 (about 1/c1), its observers' drive d = xdot - rho*(F_hat - f0); &gt; 0">
      <Real unit="m/(N.s)" start="2e-5"/>
    </ScalarVariable>
    <!-- 114 --><ScalarVariable name="bw_rho_3" valueReference="258" causality="parameter" variability="fixed" initial="exact" description="Bouc-Wen bank: fixed rho of model 3 (about 1/c1), its observers' drive d = xdot - rho*(F_hat - f0); &gt; 0">
      <Real unit="m/(N.s)" start="2.5e-5"/>
    </ScalarVariable>
    <!-- 115 --><ScalarVariable name="bw_rho_4" valueReference="259" causality="parameter" variability="fixed" initial="exact" description="Bouc-Wen bank: fixed rho of model 4 (about 1/c1), its observers' drive d = xdot - rho*(F_hat - f0); &gt; 0">
      <Real unit="m/(N.s)" start="3e-5"/>
    </ScalarVariable>
    <!-- 116 --><ScalarVariable name="bw_rho_5" valueReference="260" causality="parameter" variability="fixed" initial="exact" description="Bouc-Wen bank: fixed rho of model 5 (about 1/c1), its observers' drive d = xdot - rho*(F_hat - f0); &gt; 0">
      <Real unit="m/(N.s)" start="3.5e-5"/>
    </ScalarVariable>
    <!-- 117 --><ScalarVariable name="bw_rho_6" valueReference="261" causality="parameter" variability="fixed" initial="exact" description="Bouc-Wen bank: fixed rho of model 6 (about 1/c1), its observers' drive d = xdot - rho*(F_hat - f0); &gt; 0">
      <Real unit="m/(N.s)" start="4e-5"/>
    </ScalarVariable>
    <!-- 118 --><ScalarVariable name="bw_eta" valueReference="262" causality="parameter" variability="fixed" initial="exact" description="Bouc-Wen bank: rate eta_hat of the identifier's own voltage filter, u_hat(k+1) = a*u_hat(k) + (1 - a)*v(k), a = exp(-eta_hat*Ts); &gt; 0">
      <Real unit="1/s" start="200"/>
    </ScalarVariable>
    <!-- 119 --><ScalarVariable name="bw_selection_time" valueReference="263" causality="parameter" variability="fixed" initial="exact" description="Bouc-Wen bank: time constant tau of the model selection's exponentially weighted squared a-priori error; &gt; 0">
      <Real unit="s" start="0.5"/>
    </ScalarVariable>
    <!-- 120 --><ScalarVariable name="bw_P0" valueReference="264" causality="parameter" variability="fixed" initial="exact" description="Bouc-Wen bank: initial covariance P(0) = bw_P0*I of every model, on the scaled estimate; &gt; 0">
      <Real unit="1" start="100"/>
    </ScalarVariable>
    <!-- 121 --><ScalarVariable name="bw_covariance_trace_max" valueReference="265" causality="parameter" variability="fixed" initial="exact" description="Bouc-Wen bank: bound on the trace of each model's scaled covariance (scaled down when exceeded); &gt; 0">
      <Real unit="1" start="1e6"/>
    </ScalarVariable>
    <!-- 122 --><ScalarVariable name="bw_theta_start_1" valueReference="270" causality="parameter" variability="fixed" initial="exact" description="Initial estimate of bw_theta_1 (coefficient of w_1) for every model of the Bouc-Wen bank, e.g. a model identified before">
      <Real unit="N" start="0"/>
    </ScalarVariable>
    <!-- 123 --><ScalarVariable name="bw_theta_start_2" valueReference="271" causality="parameter" variability="fixed" initial="exact" description="Initial estimate of bw_theta_2 (coefficient of w_1*u_hat) for every model of the Bouc-Wen bank, e.g. a model identified before">
      <Real unit="N/V" start="0"/>
    </ScalarVariable>
    <!-- 124 --><ScalarVariable name="bw_theta_start_3" valueReference="272" causality="parameter" variability="fixed" initial="exact" description="Initial estimate of bw_theta_3 (coefficient of w_1*u_hat^2) for every model of the Bouc-Wen bank, e.g. a model identified before">
      <Real unit="N/V2" start="0"/>
    </ScalarVariable>
    <!-- 125 --><ScalarVariable name="bw_theta_start_4" valueReference="273" causality="parameter" variability="fixed" initial="exact" description="Initial estimate of bw_theta_4 (coefficient of w_2) for every model of the Bouc-Wen bank, e.g. a model identified before">
      <Real unit="N" start="0"/>
    </ScalarVariable>
    <!-- 126 --><ScalarVariable name="bw_theta_start_5" valueReference="274" causality="parameter" variability="fixed" initial="exact" description="Initial estimate of bw_theta_5 (coefficient of w_2*u_hat) for every model of the Bouc-Wen bank, e.g. a model identified before">
      <Real unit="N/V" start="0"/>
    </ScalarVariable>
    <!-- 127 --><ScalarVariable name="bw_theta_start_6" valueReference="275" causality="parameter" variability="fixed" initial="exact" description="Initial estimate of bw_theta_6 (coefficient of w_2*u_hat^2) for every model of the Bouc-Wen bank, e.g. a model identified before">
      <Real unit="N/V2" start="0"/>
    </ScalarVariable>
    <!-- 128 --><ScalarVariable name="bw_theta_start_7" valueReference="276" causality="parameter" variability="fixed" initial="exact" description="Initial estimate of bw_theta_7 (coefficient of w_3) for every model of the Bouc-Wen bank, e.g. a model identified before">
      <Real unit="N" start="0"/>
    </ScalarVariable>
    <!-- 129 --><ScalarVariable name="bw_theta_start_8" valueReference="277" causality="parameter" variability="fixed" initial="exact" description="Initial estimate of bw_theta_8 (coefficient of w_3*u_hat) for every model of the Bouc-Wen bank, e.g. a model identified before">
      <Real unit="N/V" start="0"/>
    </ScalarVariable>
    <!-- 130 --><ScalarVariable name="bw_theta_start_9" valueReference="278" causality="parameter" variability="fixed" initial="exact" description="Initial estimate of bw_theta_9 (coefficient of w_3*u_hat^2) for every model of the Bouc-Wen bank, e.g. a model identified before">
      <Real unit="N/V2" start="0"/>
    </ScalarVariable>
    <!-- 131 --><ScalarVariable name="bw_theta_start_10" valueReference="279" causality="parameter" variability="fixed" initial="exact" description="Initial estimate of bw_theta_10 (coefficient of w_4) for every model of the Bouc-Wen bank, e.g. a model identified before">
      <Real unit="N" start="0"/>
    </ScalarVariable>
    <!-- 132 --><ScalarVariable name="bw_theta_start_11" valueReference="280" causality="parameter" variability="fixed" initial="exact" description="Initial estimate of bw_theta_11 (coefficient of w_4*u_hat) for every model of the Bouc-Wen bank, e.g. a model identified before">
      <Real unit="N/V" start="0"/>
    </ScalarVariable>
    <!-- 133 --><ScalarVariable name="bw_theta_start_12" valueReference="281" causality="parameter" variability="fixed" initial="exact" description="Initial estimate of bw_theta_12 (coefficient of w_4*u_hat^2) for every model of the Bouc-Wen bank, e.g. a model identified before">
      <Real unit="N/V2" start="0"/>
    </ScalarVariable>
    <!-- 134 --><ScalarVariable name="bw_theta_start_13" valueReference="282" causality="parameter" variability="fixed" initial="exact" description="Initial estimate of bw_theta_13 (coefficient of w_5) for every model of the Bouc-Wen bank, e.g. a model identified before">
      <Real unit="N" start="0"/>
    </ScalarVariable>
    <!-- 135 --><ScalarVariable name="bw_theta_start_14" valueReference="283" causality="parameter" variability="fixed" initial="exact" description="Initial estimate of bw_theta_14 (coefficient of w_5*u_hat) for every model of the Bouc-Wen bank, e.g. a model identified before">
      <Real unit="N/V" start="0"/>
    </ScalarVariable>
    <!-- 136 --><ScalarVariable name="bw_theta_start_15" valueReference="284" causality="parameter" variability="fixed" initial="exact" description="Initial estimate of bw_theta_15 (coefficient of w_5*u_hat^2) for every model of the Bouc-Wen bank, e.g. a model identified before">
      <Real unit="N/V2" start="0"/>
    </ScalarVariable>
    <!-- 137 --><ScalarVariable name="bw_theta_start_16" valueReference="285" causality="parameter" variability="fixed" initial="exact" description="Initial estimate of bw_theta_16 (coefficient of w_6) for every model of the Bouc-Wen bank, e.g. a model identified before">
      <Real unit="N" start="0"/>
    </ScalarVariable>
    <!-- 138 --><ScalarVariable name="bw_theta_start_17" valueReference="286" causality="parameter" variability="fixed" initial="exact" description="Initial estimate of bw_theta_17 (coefficient of w_6*u_hat) for every model of the Bouc-Wen bank, e.g. a model identified before">
      <Real unit="N/V" start="0"/>
    </ScalarVariable>
    <!-- 139 --><ScalarVariable name="bw_theta_start_18" valueReference="287" causality="parameter" variability="fixed" initial="exact" description="Initial estimate of bw_theta_18 (coefficient of w_6*u_hat^2) for every model of the Bouc-Wen bank, e.g. a model identified before">
      <Real unit="N/V2" start="0"/>
    </ScalarVariable>
    <!-- 140 --><ScalarVariable name="bw_theta_start_19" valueReference="288" causality="parameter" variability="fixed" initial="exact" description="Initial estimate of bw_theta_19 (coefficient of xdot) for every model of the Bouc-Wen bank, e.g. a model identified before">
      <Real unit="N.s/m" displayUnit="N.s/cm" start="0"/>
    </ScalarVariable>
    <!-- 141 --><ScalarVariable name="bw_theta_start_20" valueReference="289" causality="parameter" variability="fixed" initial="exact" description="Initial estimate of bw_theta_20 (coefficient of xdot*u_hat) for every model of the Bouc-Wen bank, e.g. a model identified before">
      <Real unit="N.s/(m.V)" displayUnit="N.s/(cm.V)" start="0"/>
    </ScalarVariable>
    <!-- 142 --><ScalarVariable name="bw_theta_start_21" valueReference="290" causality="parameter" variability="fixed" initial="exact" description="Initial estimate of bw_theta_21 (coefficient of xdot*u_hat^2) for every model of the Bouc-Wen bank, e.g. a model identified before">
      <Real unit="N.s/(m.V2)" displayUnit="N.s/(cm.V2)" start="0"/>
    </ScalarVariable>
    <!-- 143 --><ScalarVariable name="bw_theta_start_22" valueReference="291" causality="parameter" variability="fixed" initial="exact" description="Initial estimate of bw_theta_22 (coefficient of x) for every model of the Bouc-Wen bank, e.g. a model identified before">
      <Real unit="N/m" displayUnit="N/cm" start="0"/>
    </ScalarVariable>
    <!-- 144 --><ScalarVariable name="bw_theta_start_23" valueReference="292" causality="parameter" variability="fixed" initial="exact" description="Initial estimate of bw_theta_23 (coefficient of 1) for every model of the Bouc-Wen bank, e.g. a model identified before">
      <Real unit="N" start="0"/>
    </ScalarVariable>
    <!-- 145 --><ScalarVariable name="v_max" valueReference="301" causality="parameter" variability="tunable" initial="exact" description="Upper end of the voltage range of v_inverse; &gt;= 0">
      <Real unit="V" min="0" start="2.25"/>
    </ScalarVariable>
    <!-- 146 --><ScalarVariable name="bw_theta_1" valueReference="60" causality="output" variability="continuous" description="Bouc-Wen bank: estimate of the coefficient of w_1 of the reported model (0 with identifier_model = 1 or 2)">
      <Real unit="N"/>
    </ScalarVariable>
    <!-- 147 --><ScalarVariable name="bw_theta_2" valueReference="61" causality="output" variability="continuous" description="Bouc-Wen bank: estimate of the coefficient of w_1*u_hat of the reported model (0 with identifier_model = 1 or 2)">
      <Real unit="N/V"/>
    </ScalarVariable>
    <!-- 148 --><ScalarVariable name="bw_theta_3" valueReference="62" causality="output" variability="continuous" description="Bouc-Wen bank: estimate of the coefficient of w_1*u_hat^2 of the reported model (0 with identifier_model = 1 or 2)">
      <Real unit="N/V2"/>
    </ScalarVariable>
    <!-- 149 --><ScalarVariable name="bw_theta_4" valueReference="63" causality="output" variability="continuous" description="Bouc-Wen bank: estimate of the coefficient of w_2 of the reported model (0 with identifier_model = 1 or 2)">
      <Real unit="N"/>
    </ScalarVariable>
    <!-- 150 --><ScalarVariable name="bw_theta_5" valueReference="64" causality="output" variability="continuous" description="Bouc-Wen bank: estimate of the coefficient of w_2*u_hat of the reported model (0 with identifier_model = 1 or 2)">
      <Real unit="N/V"/>
    </ScalarVariable>
    <!-- 151 --><ScalarVariable name="bw_theta_6" valueReference="65" causality="output" variability="continuous" description="Bouc-Wen bank: estimate of the coefficient of w_2*u_hat^2 of the reported model (0 with identifier_model = 1 or 2)">
      <Real unit="N/V2"/>
    </ScalarVariable>
    <!-- 152 --><ScalarVariable name="bw_theta_7" valueReference="66" causality="output" variability="continuous" description="Bouc-Wen bank: estimate of the coefficient of w_3 of the reported model (0 with identifier_model = 1 or 2)">
      <Real unit="N"/>
    </ScalarVariable>
    <!-- 153 --><ScalarVariable name="bw_theta_8" valueReference="67" causality="output" variability="continuous" description="Bouc-Wen bank: estimate of the coefficient of w_3*u_hat of the reported model (0 with identifier_model = 1 or 2)">
      <Real unit="N/V"/>
    </ScalarVariable>
    <!-- 154 --><ScalarVariable name="bw_theta_9" valueReference="68" causality="output" variability="continuous" description="Bouc-Wen bank: estimate of the coefficient of w_3*u_hat^2 of the reported model (0 with identifier_model = 1 or 2)">
      <Real unit="N/V2"/>
    </ScalarVariable>
    <!-- 155 --><ScalarVariable name="bw_theta_10" valueReference="69" causality="output" variability="continuous" description="Bouc-Wen bank: estimate of the coefficient of w_4 of the reported model (0 with identifier_model = 1 or 2)">
      <Real unit="N"/>
    </ScalarVariable>
    <!-- 156 --><ScalarVariable name="bw_theta_11" valueReference="70" causality="output" variability="continuous" description="Bouc-Wen bank: estimate of the coefficient of w_4*u_hat of the reported model (0 with identifier_model = 1 or 2)">
      <Real unit="N/V"/>
    </ScalarVariable>
    <!-- 157 --><ScalarVariable name="bw_theta_12" valueReference="71" causality="output" variability="continuous" description="Bouc-Wen bank: estimate of the coefficient of w_4*u_hat^2 of the reported model (0 with identifier_model = 1 or 2)">
      <Real unit="N/V2"/>
    </ScalarVariable>
    <!-- 158 --><ScalarVariable name="bw_theta_13" valueReference="72" causality="output" variability="continuous" description="Bouc-Wen bank: estimate of the coefficient of w_5 of the reported model (0 with identifier_model = 1 or 2)">
      <Real unit="N"/>
    </ScalarVariable>
    <!-- 159 --><ScalarVariable name="bw_theta_14" valueReference="73" causality="output" variability="continuous" description="Bouc-Wen bank: estimate of the coefficient of w_5*u_hat of the reported model (0 with identifier_model = 1 or 2)">
      <Real unit="N/V"/>
    </ScalarVariable>
    <!-- 160 --><ScalarVariable name="bw_theta_15" valueReference="74" causality="output" variability="continuous" description="Bouc-Wen bank: estimate of the coefficient of w_5*u_hat^2 of the reported model (0 with identifier_model = 1 or 2)">
      <Real unit="N/V2"/>
    </ScalarVariable>
    <!-- 161 --><ScalarVariable name="bw_theta_16" valueReference="75" causality="output" variability="continuous" description="Bouc-Wen bank: estimate of the coefficient of w_6 of the reported model (0 with identifier_model = 1 or 2)">
      <Real unit="N"/>
    </ScalarVariable>
    <!-- 162 --><ScalarVariable name="bw_theta_17" valueReference="76" causality="output" variability="continuous" description="Bouc-Wen bank: estimate of the coefficient of w_6*u_hat of the reported model (0 with identifier_model = 1 or 2)">
      <Real unit="N/V"/>
    </ScalarVariable>
    <!-- 163 --><ScalarVariable name="bw_theta_18" valueReference="77" causality="output" variability="continuous" description="Bouc-Wen bank: estimate of the coefficient of w_6*u_hat^2 of the reported model (0 with identifier_model = 1 or 2)">
      <Real unit="N/V2"/>
    </ScalarVariable>
    <!-- 164 --><ScalarVariable name="bw_theta_19" valueReference="78" causality="output" variability="continuous" description="Bouc-Wen bank: estimate of the coefficient of xdot of the reported model (0 with identifier_model = 1 or 2)">
      <Real unit="N.s/m" displayUnit="N.s/cm"/>
    </ScalarVariable>
    <!-- 165 --><ScalarVariable name="bw_theta_20" valueReference="79" causality="output" variability="continuous" description="Bouc-Wen bank: estimate of the coefficient of xdot*u_hat of the reported model (0 with identifier_model = 1 or 2)">
      <Real unit="N.s/(m.V)" displayUnit="N.s/(cm.V)"/>
    </ScalarVariable>
    <!-- 166 --><ScalarVariable name="bw_theta_21" valueReference="80" causality="output" variability="continuous" description="Bouc-Wen bank: estimate of the coefficient of xdot*u_hat^2 of the reported model (0 with identifier_model = 1 or 2)">
      <Real unit="N.s/(m.V2)" displayUnit="N.s/(cm.V2)"/>
    </ScalarVariable>
    <!-- 167 --><ScalarVariable name="bw_theta_22" valueReference="81" causality="output" variability="continuous" description="Bouc-Wen bank: estimate of the coefficient of x of the reported model (0 with identifier_model = 1 or 2)">
      <Real unit="N/m" displayUnit="N/cm"/>
    </ScalarVariable>
    <!-- 168 --><ScalarVariable name="bw_theta_23" valueReference="82" causality="output" variability="continuous" description="Bouc-Wen bank: estimate of the coefficient of 1 of the reported model (0 with identifier_model = 1 or 2)">
      <Real unit="N"/>
    </ScalarVariable>
    <!-- 169 --><ScalarVariable name="bw_rho" valueReference="83" causality="output" variability="continuous" description="Bouc-Wen bank: rho of the reported model (0 with identifier_model = 1 or 2)">
      <Real unit="m/(N.s)"/>
    </ScalarVariable>
    <!-- 170 --><ScalarVariable name="bw_selected" valueReference="1002" causality="output" variability="discrete" description="Bouc-Wen bank: index m* of the reported model, the one with the smallest recent a-priori error when the latest sample was taken (1 before the first sample; 0 with identifier_model = 1 or 2)">
      <Integer/>
    </ScalarVariable>
    <!-- 171 --><ScalarVariable name="u_hat" valueReference="84" causality="output" variability="continuous" description="The voltage the identified model uses at the next sample: the identifier's filtered voltage u_hat (identifier_model = 3), the input v (negative as 0) otherwise; F_hat after the next step = F_hat_v0 + dF_hat_dv*u_hat + d2F_hat_dv2*u_hat^2/2">
      <Real unit="V"/>
    </ScalarVariable>
    <!-- 172 --><ScalarVariable name="d2F_hat_dv2" valueReference="85" causality="output" variability="continuous" description="Steady-voltage map: second derivative of F_hat_ss(v) = F_hat_v0 + dF_hat_dv*v + d2F_hat_dv2*v^2/2 (0 with identifier_model = 1 or 2)">
      <Real unit="N/V2"/>
    </ScalarVariable>
    <!-- 173 --><ScalarVariable name="v_inverse" valueReference="86" causality="output" variability="continuous" description="The voltage in [0, v_max] whose steady-voltage map F_hat_ss(v) is nearest F_desired (the smallest where several are); without voltage sensitivity the clipped-optimal rule: v_max if (F_desired - F_fit)*F_fit &gt; 0, else 0, F_fit = F or F_measured by identifier_source">
      <Real unit="V"/>
    </ScalarVariable>
  </ModelVariables>

  <ModelStructure>
    <Outputs>
      <!-- F = c1(u)*ydot + k1*(x - x0) and ydot depends on x and xdot (Eq. 1a); v acts through u only -->
      <Unknown index="5" dependencies="1 2"/>
      <!-- the identifier outputs are those of the latest sample; z, y, u are states -->
      <Unknown index="6" dependencies=""/>
      <Unknown index="7" dependencies=""/>
      <Unknown index="8" dependencies=""/>
      <Unknown index="9" dependencies=""/>
      <Unknown index="10" dependencies=""/>
      <Unknown index="11" dependencies=""/>
      <Unknown index="12" dependencies=""/>
      <Unknown index="13" dependencies=""/>
      <Unknown index="14" dependencies=""/>
      <Unknown index="15" dependencies=""/>
      <Unknown index="16" dependencies=""/>
      <Unknown index="17" dependencies=""/>
      <Unknown index="18" dependencies=""/>
      <Unknown index="19" dependencies=""/>
      <!-- the bank: outputs of the latest sample -->
      <Unknown index="79" dependencies=""/>
      <Unknown index="80" dependencies=""/>
      <Unknown index="81" dependencies=""/>
      <Unknown index="82" dependencies=""/>
      <Unknown index="83" dependencies=""/>
      <Unknown index="84" dependencies=""/>
      <Unknown index="85" dependencies=""/>
      <Unknown index="86" dependencies=""/>
      <Unknown index="87" dependencies=""/>
      <Unknown index="88" dependencies=""/>
      <Unknown index="89" dependencies=""/>
      <Unknown index="90" dependencies=""/>
      <Unknown index="91" dependencies=""/>
      <Unknown index="92" dependencies=""/>
      <Unknown index="93" dependencies=""/>
      <Unknown index="94" dependencies=""/>
      <Unknown index="95" dependencies=""/>
      <Unknown index="96" dependencies=""/>
      <Unknown index="97" dependencies=""/>
      <Unknown index="98" dependencies=""/>
      <Unknown index="99" dependencies=""/>
      <Unknown index="100" dependencies=""/>
      <Unknown index="101" dependencies=""/>
      <Unknown index="102" dependencies=""/>
      <!-- the inverse model at the current inputs: x enters through the bank's x term, xdot through every term -->
      <Unknown index="103" dependencies="1 2"/>
      <Unknown index="104" dependencies="2"/>
      <!-- the Bouc-Wen bank: outputs of the latest sample -->
      <Unknown index="146" dependencies=""/>
      <Unknown index="147" dependencies=""/>
      <Unknown index="148" dependencies=""/>
      <Unknown index="149" dependencies=""/>
      <Unknown index="150" dependencies=""/>
      <Unknown index="151" dependencies=""/>
      <Unknown index="152" dependencies=""/>
      <Unknown index="153" dependencies=""/>
      <Unknown index="154" dependencies=""/>
      <Unknown index="155" dependencies=""/>
      <Unknown index="156" dependencies=""/>
      <Unknown index="157" dependencies=""/>
      <Unknown index="158" dependencies=""/>
      <Unknown index="159" dependencies=""/>
      <Unknown index="160" dependencies=""/>
      <Unknown index="161" dependencies=""/>
      <Unknown index="162" dependencies=""/>
      <Unknown index="163" dependencies=""/>
      <Unknown index="164" dependencies=""/>
      <Unknown index="165" dependencies=""/>
      <Unknown index="166" dependencies=""/>
      <Unknown index="167" dependencies=""/>
      <Unknown index="168" dependencies=""/>
      <Unknown index="169" dependencies=""/>
      <Unknown index="170" dependencies=""/>
      <!-- u_hat is the input v itself for identifier_model = 1, 2 -->
      <Unknown index="171" dependencies="3"/>
      <!-- the xdot*u_hat^2 term of the Bouc-Wen bank -->
      <Unknown index="172" dependencies="2"/>
      <!-- the steady-voltage map at x, xdot inverted at F_desired; the fallback compares F_desired with F (x, xdot) or F_measured -->
      <Unknown index="173" dependencies="1 2 4 105"/>
    </Outputs>
    <InitialUnknowns>
      <!-- At the start y = x, z = 0, u = 0: F = c1a*c0a*xdot/(c0a + c1a) + k1*(x - x0) -->
      <Unknown index="5" dependencies="1 2 20 23 25 26"/>
      <!-- no sample has been processed yet: F_hat = F_error = 0 -->
      <Unknown index="6" dependencies=""/>
      <Unknown index="7" dependencies=""/>
      <!-- theta = theta_start; Eq. (17) from theta_start and sigma2 -->
      <Unknown index="8" dependencies="39"/>
      <Unknown index="9" dependencies="40"/>
      <Unknown index="10" dependencies="41"/>
      <Unknown index="11" dependencies="42"/>
      <Unknown index="12" dependencies="39"/>
      <Unknown index="13" dependencies="38 42"/>
      <Unknown index="14" dependencies="38 39 40 42"/>
      <Unknown index="15" dependencies="40 41"/>
      <!-- z_hat(0) = 0, z(0) = 0, y(0) = x(0), u(0) = 0 -->
      <Unknown index="16" dependencies=""/>
      <Unknown index="17" dependencies=""/>
      <Unknown index="18" dependencies="1"/>
      <Unknown index="19" dependencies=""/>
      <!-- bank: theta = bank_theta_start with identifier_model = 2, 0 otherwise -->
      <Unknown index="79" dependencies="52 59"/>
      <Unknown index="80" dependencies="52 60"/>
      <Unknown index="81" dependencies="52 61"/>
      <Unknown index="82" dependencies="52 62"/>
      <Unknown index="83" dependencies="52 63"/>
      <Unknown index="84" dependencies="52 64"/>
      <Unknown index="85" dependencies="52 65"/>
      <Unknown index="86" dependencies="52 66"/>
      <Unknown index="87" dependencies="52 67"/>
      <Unknown index="88" dependencies="52 68"/>
      <Unknown index="89" dependencies="52 69"/>
      <Unknown index="90" dependencies="52 70"/>
      <Unknown index="91" dependencies="52 71"/>
      <Unknown index="92" dependencies="52 72"/>
      <Unknown index="93" dependencies="52 73"/>
      <Unknown index="94" dependencies="52 74"/>
      <Unknown index="95" dependencies="52 75"/>
      <Unknown index="96" dependencies="52 76"/>
      <Unknown index="97" dependencies="52 77"/>
      <Unknown index="98" dependencies="52 78"/>
      <!-- sliding values, stiffness and offset are those of the latest sample: none yet -->
      <Unknown index="99" dependencies=""/>
      <Unknown index="100" dependencies=""/>
      <Unknown index="101" dependencies=""/>
      <Unknown index="102" dependencies=""/>
      <!-- with z_hat = 0: theta4_start*xdot (paper), or the bank's (or the Bouc-Wen bank's) xdot, x and 1 terms -->
      <Unknown index="103" dependencies="1 2 42 52 75 77 78 140 143 144"/>
      <!-- with z_hat = 0: 0 (paper), or the bank's xdot*v term, or the Bouc-Wen bank's xdot*u_hat term -->
      <Unknown index="104" dependencies="2 52 76 141"/>
      <!-- Bouc-Wen bank: theta = bw_theta_start with identifier_model = 3, 0 otherwise; rho of model 1 -->
      <Unknown index="146" dependencies="52 122"/>
      <Unknown index="147" dependencies="52 123"/>
      <Unknown index="148" dependencies="52 124"/>
      <Unknown index="149" dependencies="52 125"/>
      <Unknown index="150" dependencies="52 126"/>
      <Unknown index="151" dependencies="52 127"/>
      <Unknown index="152" dependencies="52 128"/>
      <Unknown index="153" dependencies="52 129"/>
      <Unknown index="154" dependencies="52 130"/>
      <Unknown index="155" dependencies="52 131"/>
      <Unknown index="156" dependencies="52 132"/>
      <Unknown index="157" dependencies="52 133"/>
      <Unknown index="158" dependencies="52 134"/>
      <Unknown index="159" dependencies="52 135"/>
      <Unknown index="160" dependencies="52 136"/>
      <Unknown index="161" dependencies="52 137"/>
      <Unknown index="162" dependencies="52 138"/>
      <Unknown index="163" dependencies="52 139"/>
      <Unknown index="164" dependencies="52 140"/>
      <Unknown index="165" dependencies="52 141"/>
      <Unknown index="166" dependencies="52 142"/>
      <Unknown index="167" dependencies="52 143"/>
      <Unknown index="168" dependencies="52 144"/>
      <Unknown index="169" dependencies="52 112"/>
      <Unknown index="170" dependencies="52"/>
      <!-- u_hat(0) = 0 (model 3) or v -->
      <Unknown index="171" dependencies="3 52"/>
      <!-- with w = 0: the xdot*u_hat^2 start term -->
      <Unknown index="172" dependencies="2 52 142"/>
      <!-- the map of the start values (F_hat_v0, dF_hat_dv, d2F_hat_dv2) inverted; the fallback with F -->
      <Unknown index="173" dependencies="1 2 4 20 23 25 26 35 42 52 75 76 77 78 105 140 141 142 143 144 145"/>
    </InitialUnknowns>
  </ModelStructure>

</fmiModelDescription>
