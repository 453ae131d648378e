<?xml version="1.0"?>
<!-- Large greenhouse (issue 9): a 100 m x 40 m hall, 24 static anchors in three rows (y = -18, 0, 18 m,
     every 12.5 m), 256 agents staggered on one 240 m loop around the hall (about 0.9 m apart), a
     no-coverage zone over the middle crop field, and range-limited everything: an anchor is heard
     within 20 m, a peer within 12 m; each agent ranges round-robin with the peers it hears and each
     dynamic anchor shares the 400 packets/s budget with its neighbourhood.
     Run: ./swarmulator --conf conf/large.xml   (about 256 x the cost of one agent; --set agents=N scales it)
     Preferences not given here take the defaults (README, "Preference reference"). -->
<parameters>
  <agents>256</agents>
  <duration_s>60</duration_s>
  <coverage>limited</coverage>
  <ranging_hz>10</ranging_hz>
  <trajectory_file>../trajectories/large_loop.txt</trajectory_file>
  <!-- three rows of eight anchors; 24 x 25 Hz = 600 packets/s in one TDMA frame -->
  <anchors>-43.75,-18; -31.25,-18; -18.75,-18; -6.25,-18; 6.25,-18; 18.75,-18; 31.25,-18; 43.75,-18; -43.75,0; -31.25,0; -18.75,0; -6.25,0; 6.25,0; 18.75,0; 31.25,0; 43.75,0; -43.75,18; -31.25,18; -18.75,18; -6.25,18; 6.25,18; 18.75,18; 31.25,18; 43.75,18</anchors>
  <anchor_rate_hz>25</anchor_rate_hz>
  <anchor_range_m>20</anchor_range_m>
  <!-- the crop field between the rows: the loop's long sides (y = +-15 m) cross it for 30 m -->
  <zone_center_x_m>0</zone_center_x_m>
  <zone_center_y_m>0</zone_center_y_m>
  <zone_size_x_m>30</zone_size_x_m>
  <zone_size_y_m>34</zone_size_y_m>
  <twr_range_m>12</twr_range_m>
  <!-- broadcast: the neighbourhood, not the swarm, shares a channel here (about 25 peers within 12 m at 256 agents):
       the channel-load rule of 26 agents (uwb_sr_period_ms) gives 51 ms; the derived default (0) would take all 256 -->
  <bcast_period_ms>50</bcast_period_ms>
</parameters>
