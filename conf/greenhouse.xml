<?xml version="1.0"?>
<!-- Greenhouse scenario (issue 3): a large no-coverage crop field north of the
     anchored corridor. Agents 0-2 (relays) hover 2 m outside the field, at the edge
     of the anchors' y span (y = 3 m), where the static anchors are heard and hold them
     under the measured persistent errors (docs/errors.md, "The large greenhouse");
     agent 3 (the worker) flies along crop rows 7-9 m
     inside the field. All four range with each other, so the relays carry the
     anchor network to the worker. Run: ./swarmulator --conf conf/greenhouse.xml
     Preferences not given here take the defaults of conf/parameters.xml's
     reference (see README, "Preference reference"). -->
<parameters>
  <agents>4</agents>
  <!-- two loops of the worker's 88 s row path [s] -->
  <duration_s>176</duration_s>
  <scheme>default</scheme>
  <coverage>limited</coverage>
  <ranging_hz>10</ranging_hz>
  <!-- per-agent files agent0.txt .. agent3.txt beside this default take precedence -->
  <trajectory_file>../trajectories/greenhouse/agent.txt</trajectory_file>
  <stagger_agents>false</stagger_agents>
  <groups>relays:0,1,2; worker:3</groups>
  <!-- the corridor's anchors, as in the reference scenario -->
  <anchors>-12,-1.5; 12,-1.5; -12,-3; 12,-3; -12,1.5; 12,1.5; -12,3; 12,3</anchors>
  <!-- LPS hardware range [m] -->
  <anchor_range_m>20</anchor_range_m>
  <!-- the crop field: x in [-30, 30], y in [5, 35] -->
  <zone_center_x_m>0</zone_center_x_m>
  <zone_center_y_m>20</zone_center_y_m>
  <zone_size_x_m>60</zone_size_x_m>
  <zone_size_y_m>30</zone_size_y_m>
  <!-- Plant rows (0.8 m wide racks along x at y = 7, 10, 13, 16 m), used by the UWB channel:
       ./swarmulator --conf conf/greenhouse.xml --set channel=fitted [--set robust=cauchy]
       (docs/channel.md). Wooden shelves are the dataset's closest material to a rack of plants
       (an assumption: UTIL has no plants). The worker flies the gaps at y = 12 and 14 m, so its
       ranges to the relays (y = 3 m) cross two or three rows. -->
  <obstacles>
    <obstacle material="wooden_shelf">-28,6.6; 28,6.6; 28,7.4; -28,7.4; -28,6.6</obstacle>
    <obstacle material="wooden_shelf">-28,9.6; 28,9.6; 28,10.4; -28,10.4; -28,9.6</obstacle>
    <obstacle material="wooden_shelf">-28,12.6; 28,12.6; 28,13.4; -28,13.4; -28,12.6</obstacle>
    <obstacle material="wooden_shelf">-28,15.6; 28,15.6; 28,16.4; -28,16.4; -28,15.6</obstacle>
  </obstacles>
</parameters>
