<?xml version="1.0" encoding="UTF-8" ?>
<OpenSimDocument Version="40000">
  <ExternalLoads name="walk_loads">
    <objects>
      <ExternalForce name="plate1">
        <applied_to_body>calcn_r</applied_to_body>
        <force_expressed_in_body>ground</force_expressed_in_body>
        <point_expressed_in_body>ground</point_expressed_in_body>
        <force_identifier>grforce1_f</force_identifier>
        <point_identifier>grforce1_p</point_identifier>
        <torque_identifier>grforce1_t</torque_identifier>
      </ExternalForce>
      <ExternalForce name="plate2">
        <applied_to_body>calcn_l</applied_to_body>
        <force_identifier>grforce2_f</force_identifier>
        <point_identifier>grforce2_p</point_identifier>
        <torque_identifier>grforce2_t</torque_identifier>
      </ExternalForce>
      <ExternalForce name="plate3">
        <applied_to_body>calcn_r</applied_to_body>
        <force_identifier>grforce3_f</force_identifier>
        <point_identifier>grforce3_p</point_identifier>
        <torque_identifier>grforce3_t</torque_identifier>
      </ExternalForce>
    </objects>
    <datafile>walk_01_grf.mot</datafile>
  </ExternalLoads>
</OpenSimDocument>
