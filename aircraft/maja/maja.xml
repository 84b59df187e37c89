<?xml version="1.0"?>
<!--
  Bormatec Maja, JSBSim model written for coverage-harness (not derived from any other model file).

  Geometry and masses from the thesis's Table 6.1: span 2.2 m, length 1.2 m, empty 2.5 kg, max
  3.0 kg; flown at 2.8 kg (0.3 kg payload point mass). Wing area 0.60 m2 (aspect ratio 8.1,
  mean chord 0.28 m) is an estimate for the Maja's constant-chord wing.

  Aerodynamics: a linear small-UAV model with a tabulated lift curve.
    - lift slope 5.0 /rad (finite-wing value for AR 8), CL0 0.20, CLmax 1.10 at 11 deg,
      stall break beyond it; at 2.8 kg this puts 1-g stall near 8.3 m/s, below the thesis's
      10 m/s minimum flight speed.
    - drag polar CD = 0.035 + CL^2 / (pi e AR), e = 0.75, plus a post-stall rise.
    - static margin about 12 % (Cm_alpha -0.6), pitch damping Cm_q -12, roll damping Cl_p -0.5,
      yaw damping Cn_r -0.10, weathercock Cn_beta 0.07, dihedral Cl_beta -0.10, Cl_r 0.08
      (about CL/4); Cl_beta Cn_r > Cl_r Cn_beta, so the spiral mode is stable.
  Sign conventions of the surface properties (used by the actuator map, see README.md):
    fcs/aileron-pos-rad  > 0 rolls right      (Cl_da > 0)
    fcs/elevator-pos-rad > 0 trailing edge down, pitches nose down (Cm_de < 0)
    fcs/rudder-pos-rad   > 0 trailing edge left, yaws nose left    (Cn_dr < 0)
  Structural frame: x aft from the nose, y right, z up, metres.
-->
<fdm_config name="maja" version="2.0" release="ALPHA">

  <fileheader>
    <author>coverage-harness</author>
    <description>Bormatec Maja 2.2 m pusher survey UAV</description>
  </fileheader>

  <metrics>
    <wingarea unit="M2">0.60</wingarea>
    <wingspan unit="M">2.20</wingspan>
    <chord unit="M">0.28</chord>
    <htailarea unit="M2">0.10</htailarea>
    <htailarm unit="M">0.75</htailarm>
    <vtailarea unit="M2">0.05</vtailarea>
    <vtailarm unit="M">0.75</vtailarm>
    <location name="AERORP" unit="M"><x>0.40</x><y>0</y><z>0</z></location>
    <location name="EYEPOINT" unit="M"><x>0.10</x><y>0</y><z>0.05</z></location>
    <location name="VRP" unit="M"><x>0.40</x><y>0</y><z>0</z></location>
  </metrics>

  <mass_balance>
    <ixx unit="KG*M2">0.30</ixx>
    <iyy unit="KG*M2">0.22</iyy>
    <izz unit="KG*M2">0.48</izz>
    <ixz unit="KG*M2">0.0</ixz>
    <emptywt unit="KG">2.5</emptywt>
    <location name="CG" unit="M"><x>0.40</x><y>0</y><z>0</z></location>
    <pointmass name="payload">
      <weight unit="KG">0.3</weight>
      <location unit="M"><x>0.40</x><y>0</y><z>0</z></location>
    </pointmass>
  </mass_balance>

  <!-- Simple fixed tricycle gear so the aircraft rests level at home and can make a ground-roll
       take-off; extra structure contacts keep the tail and wing tips out of the ground. -->
  <ground_reactions>
    <contact type="BOGEY" name="NOSE">
      <location unit="M"><x>0.10</x><y>0</y><z>-0.15</z></location>
      <static_friction>0.8</static_friction>
      <dynamic_friction>0.5</dynamic_friction>
      <rolling_friction>0.03</rolling_friction>
      <spring_coeff unit="N/M">2000</spring_coeff>
      <damping_coeff unit="N/M/SEC">60</damping_coeff>
      <max_steer unit="DEG">0</max_steer>
      <brake_group>NONE</brake_group>
      <retractable>0</retractable>
    </contact>
    <contact type="BOGEY" name="LEFT_MAIN">
      <location unit="M"><x>0.48</x><y>-0.22</y><z>-0.15</z></location>
      <static_friction>0.8</static_friction>
      <dynamic_friction>0.5</dynamic_friction>
      <rolling_friction>0.03</rolling_friction>
      <spring_coeff unit="N/M">3000</spring_coeff>
      <damping_coeff unit="N/M/SEC">80</damping_coeff>
      <max_steer unit="DEG">0</max_steer>
      <brake_group>NONE</brake_group>
      <retractable>0</retractable>
    </contact>
    <contact type="BOGEY" name="RIGHT_MAIN">
      <location unit="M"><x>0.48</x><y>0.22</y><z>-0.15</z></location>
      <static_friction>0.8</static_friction>
      <dynamic_friction>0.5</dynamic_friction>
      <rolling_friction>0.03</rolling_friction>
      <spring_coeff unit="N/M">3000</spring_coeff>
      <damping_coeff unit="N/M/SEC">80</damping_coeff>
      <max_steer unit="DEG">0</max_steer>
      <brake_group>NONE</brake_group>
      <retractable>0</retractable>
    </contact>
    <contact type="STRUCTURE" name="TAIL">
      <location unit="M"><x>1.15</x><y>0</y><z>-0.05</z></location>
      <static_friction>0.8</static_friction>
      <dynamic_friction>0.5</dynamic_friction>
      <spring_coeff unit="N/M">3000</spring_coeff>
      <damping_coeff unit="N/M/SEC">100</damping_coeff>
    </contact>
    <contact type="STRUCTURE" name="LEFT_TIP">
      <location unit="M"><x>0.40</x><y>-1.10</y><z>0.05</z></location>
      <static_friction>0.8</static_friction>
      <dynamic_friction>0.5</dynamic_friction>
      <spring_coeff unit="N/M">3000</spring_coeff>
      <damping_coeff unit="N/M/SEC">100</damping_coeff>
    </contact>
    <contact type="STRUCTURE" name="RIGHT_TIP">
      <location unit="M"><x>0.40</x><y>1.10</y><z>0.05</z></location>
      <static_friction>0.8</static_friction>
      <dynamic_friction>0.5</dynamic_friction>
      <spring_coeff unit="N/M">3000</spring_coeff>
      <damping_coeff unit="N/M/SEC">100</damping_coeff>
    </contact>
  </ground_reactions>

  <!-- Pusher electric motor + 13x6.5 in propeller: a quasi-steady model tabulated in
       engine/maja_propulsion.xml (see engine/derive_propulsion.py for why and how). Its thrust
       acts along body x on the centreline at the propeller; propeller torque is neglected
       (about 0.15 N m at cruise against about 16 N m of aileron authority). -->
  <system file="maja_propulsion"/>

  <external_reactions>
    <force name="propeller" frame="BODY">
      <location unit="M"><x>0.80</x><y>0</y><z>0</z></location>
      <direction><x>1</x><y>0</y><z>0</z></direction>
    </force>
  </external_reactions>

  <!-- The *-trim-cmd-norm inputs exist for JSBSim's own trim routine (characterisation); the
       autopilot drives only the *-cmd-norm properties and the trims stay 0 in flight.
       Servos: +-20 deg ailerons and elevator, +-25 deg rudder, 6 rad/s slew (about 0.1 s per
       60 deg, a standard digital micro servo), first-order lag with a 25 ms time constant. -->
  <flight_control name="maja_fcs">
    <channel name="roll">
      <summer name="fcs/aileron-sum">
        <input>fcs/aileron-cmd-norm</input>
        <input>fcs/roll-trim-cmd-norm</input>
        <clipto><min>-1</min><max>1</max></clipto>
      </summer>
      <pure_gain name="fcs/aileron-cmd-rad">
        <input>fcs/aileron-sum</input>
        <gain>0.349</gain>
        <clipto><min>-0.349</min><max>0.349</max></clipto>
      </pure_gain>
      <actuator name="fcs/aileron-servo">
        <input>fcs/aileron-cmd-rad</input>
        <lag>40</lag>
        <rate_limit>6.0</rate_limit>
        <clipto><min>-0.349</min><max>0.349</max></clipto>
        <output>fcs/aileron-pos-rad</output>
      </actuator>
    </channel>
    <channel name="pitch">
      <summer name="fcs/elevator-sum">
        <input>fcs/elevator-cmd-norm</input>
        <input>fcs/pitch-trim-cmd-norm</input>
        <clipto><min>-1</min><max>1</max></clipto>
      </summer>
      <pure_gain name="fcs/elevator-cmd-rad">
        <input>fcs/elevator-sum</input>
        <gain>0.349</gain>
        <clipto><min>-0.349</min><max>0.349</max></clipto>
      </pure_gain>
      <actuator name="fcs/elevator-servo">
        <input>fcs/elevator-cmd-rad</input>
        <lag>40</lag>
        <rate_limit>6.0</rate_limit>
        <clipto><min>-0.349</min><max>0.349</max></clipto>
        <output>fcs/elevator-pos-rad</output>
      </actuator>
    </channel>
    <channel name="yaw">
      <summer name="fcs/rudder-sum">
        <input>fcs/rudder-cmd-norm</input>
        <input>fcs/yaw-trim-cmd-norm</input>
        <clipto><min>-1</min><max>1</max></clipto>
      </summer>
      <pure_gain name="fcs/rudder-cmd-rad">
        <input>fcs/rudder-sum</input>
        <gain>0.436</gain>
        <clipto><min>-0.436</min><max>0.436</max></clipto>
      </pure_gain>
      <actuator name="fcs/rudder-servo">
        <input>fcs/rudder-cmd-rad</input>
        <lag>40</lag>
        <rate_limit>6.0</rate_limit>
        <clipto><min>-0.436</min><max>0.436</max></clipto>
        <output>fcs/rudder-pos-rad</output>
      </actuator>
    </channel>
  </flight_control>

  <aerodynamics>
    <!-- lift curve with stall: CL against angle of attack -->
    <function name="aero/maja/CL-alpha">
      <table>
        <independentVar lookup="row">aero/alpha-rad</independentVar>
        <tableData>
          -1.57  0.00
          -0.40 -0.60
          -0.20 -0.55
          -0.10 -0.30
           0.00  0.20
           0.16  1.00
           0.19  1.10
           0.22  1.04
           0.26  0.85
           0.35  0.75
           0.60  0.85
           1.00  0.55
           1.57  0.00
        </tableData>
      </table>
    </function>
    <!-- extra drag of separated flow beyond the stall -->
    <function name="aero/maja/CD-stall">
      <table>
        <independentVar lookup="row">aero/alpha-rad</independentVar>
        <tableData>
          -1.57  1.20
          -0.40  0.25
          -0.20  0.02
          -0.15  0.00
           0.19  0.00
           0.26  0.06
           0.35  0.15
           0.60  0.45
           1.57  1.20
        </tableData>
      </table>
    </function>

    <axis name="LIFT">
      <function name="aero/force/lift_alpha">
        <description>Lift from angle of attack (tabulated, with stall)</description>
        <product>
          <property>aero/qbar-area</property>
          <property>aero/maja/CL-alpha</property>
        </product>
      </function>
      <function name="aero/force/lift_q">
        <description>Lift from pitch rate (tail)</description>
        <product>
          <property>aero/qbar-area</property>
          <property>aero/ci2vel</property>
          <property>velocities/q-aero-rad_sec</property>
          <value>5.0</value>
        </product>
      </function>
      <function name="aero/force/lift_de">
        <description>Lift from elevator (trailing edge down adds lift)</description>
        <product>
          <property>aero/qbar-area</property>
          <property>fcs/elevator-pos-rad</property>
          <value>0.30</value>
        </product>
      </function>
    </axis>

    <axis name="DRAG">
      <function name="aero/force/drag_basic">
        <description>Parasite drag</description>
        <product>
          <property>aero/qbar-area</property>
          <value>0.035</value>
        </product>
      </function>
      <function name="aero/force/drag_induced">
        <description>Induced drag CL^2/(pi e AR), e 0.75, AR 8.07</description>
        <product>
          <property>aero/qbar-area</property>
          <property>aero/maja/CL-alpha</property>
          <property>aero/maja/CL-alpha</property>
          <value>0.0526</value>
        </product>
      </function>
      <function name="aero/force/drag_stall">
        <description>Post-stall drag rise</description>
        <product>
          <property>aero/qbar-area</property>
          <property>aero/maja/CD-stall</property>
        </product>
      </function>
      <function name="aero/force/drag_beta">
        <description>Drag from sideslip</description>
        <product>
          <property>aero/qbar-area</property>
          <property>aero/beta-rad</property>
          <property>aero/beta-rad</property>
          <value>0.20</value>
        </product>
      </function>
      <function name="aero/force/drag_de">
        <description>Drag from elevator deflection</description>
        <product>
          <property>aero/qbar-area</property>
          <abs><property>fcs/elevator-pos-rad</property></abs>
          <value>0.03</value>
        </product>
      </function>
    </axis>

    <axis name="SIDE">
      <function name="aero/force/side_beta">
        <description>Side force from sideslip</description>
        <product>
          <property>aero/qbar-area</property>
          <property>aero/beta-rad</property>
          <value>-0.35</value>
        </product>
      </function>
      <function name="aero/force/side_dr">
        <description>Side force from rudder (trailing edge left pushes the fin right)</description>
        <product>
          <property>aero/qbar-area</property>
          <property>fcs/rudder-pos-rad</property>
          <value>0.12</value>
        </product>
      </function>
    </axis>

    <axis name="ROLL">
      <function name="aero/moment/roll_beta">
        <description>Dihedral effect</description>
        <product>
          <property>aero/qbar-area</property>
          <property>metrics/bw-ft</property>
          <property>aero/beta-rad</property>
          <value>-0.10</value>
        </product>
      </function>
      <function name="aero/moment/roll_p">
        <description>Roll damping</description>
        <product>
          <property>aero/qbar-area</property>
          <property>metrics/bw-ft</property>
          <property>aero/bi2vel</property>
          <property>velocities/p-aero-rad_sec</property>
          <value>-0.50</value>
        </product>
      </function>
      <function name="aero/moment/roll_r">
        <description>Roll from yaw rate</description>
        <product>
          <property>aero/qbar-area</property>
          <property>metrics/bw-ft</property>
          <property>aero/bi2vel</property>
          <property>velocities/r-aero-rad_sec</property>
          <value>0.08</value>
        </product>
      </function>
      <function name="aero/moment/roll_da">
        <description>Roll from ailerons</description>
        <product>
          <property>aero/qbar-area</property>
          <property>metrics/bw-ft</property>
          <property>fcs/aileron-pos-rad</property>
          <value>0.25</value>
        </product>
      </function>
    </axis>

    <axis name="PITCH">
      <function name="aero/moment/pitch_basic">
        <description>Zero-alpha pitching moment (tail incidence): trims near 15 m/s hands-off</description>
        <product>
          <property>aero/qbar-area</property>
          <property>metrics/cbarw-ft</property>
          <value>0.016</value>
        </product>
      </function>
      <function name="aero/moment/pitch_alpha">
        <description>Static stability (12 % static margin)</description>
        <product>
          <property>aero/qbar-area</property>
          <property>metrics/cbarw-ft</property>
          <property>aero/alpha-rad</property>
          <value>-0.60</value>
        </product>
      </function>
      <function name="aero/moment/pitch_q">
        <description>Pitch damping</description>
        <product>
          <property>aero/qbar-area</property>
          <property>metrics/cbarw-ft</property>
          <property>aero/ci2vel</property>
          <property>velocities/q-aero-rad_sec</property>
          <value>-12.0</value>
        </product>
      </function>
      <function name="aero/moment/pitch_alphadot">
        <description>Pitch damping from downwash lag</description>
        <product>
          <property>aero/qbar-area</property>
          <property>metrics/cbarw-ft</property>
          <property>aero/ci2vel</property>
          <property>aero/alphadot-rad_sec</property>
          <value>-4.0</value>
        </product>
      </function>
      <function name="aero/moment/pitch_de">
        <description>Pitch from elevator</description>
        <product>
          <property>aero/qbar-area</property>
          <property>metrics/cbarw-ft</property>
          <property>fcs/elevator-pos-rad</property>
          <value>-1.00</value>
        </product>
      </function>
    </axis>

    <axis name="YAW">
      <function name="aero/moment/yaw_beta">
        <description>Weathercock stability</description>
        <product>
          <property>aero/qbar-area</property>
          <property>metrics/bw-ft</property>
          <property>aero/beta-rad</property>
          <value>0.07</value>
        </product>
      </function>
      <function name="aero/moment/yaw_p">
        <description>Adverse yaw from roll rate</description>
        <product>
          <property>aero/qbar-area</property>
          <property>metrics/bw-ft</property>
          <property>aero/bi2vel</property>
          <property>velocities/p-aero-rad_sec</property>
          <value>-0.04</value>
        </product>
      </function>
      <function name="aero/moment/yaw_r">
        <description>Yaw damping</description>
        <product>
          <property>aero/qbar-area</property>
          <property>metrics/bw-ft</property>
          <property>aero/bi2vel</property>
          <property>velocities/r-aero-rad_sec</property>
          <value>-0.10</value>
        </product>
      </function>
      <function name="aero/moment/yaw_da">
        <description>Adverse yaw from ailerons</description>
        <product>
          <property>aero/qbar-area</property>
          <property>metrics/bw-ft</property>
          <property>fcs/aileron-pos-rad</property>
          <value>-0.01</value>
        </product>
      </function>
      <function name="aero/moment/yaw_dr">
        <description>Yaw from rudder (trailing edge left yaws nose left)</description>
        <product>
          <property>aero/qbar-area</property>
          <property>metrics/bw-ft</property>
          <property>fcs/rudder-pos-rad</property>
          <value>-0.06</value>
        </product>
      </function>
    </axis>
  </aerodynamics>
</fdm_config>
