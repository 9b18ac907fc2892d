# The corners of a 2 m square at 1.5 m, one waypoint at a time (RotorS's way: waypoint i is the
# reference for its own wait time), turning 90 deg at each corner. The flight starts hovering at
# the first corner and lasts the sum of the wait times (34 s). The waypoints are the bundled
# waypoint file config/waypoints/square.txt; each corner's settling time (within 0.1 m for 3 s,
# as RotorS's waypoints_eval measures it) goes into summary.json.
name: square
initial_state:
  position: {value: [1.0, 1.0, 1.5], unit: m}
  rotor_speed: hover
trajectory:
  type: waypoints
  file: square
