# Two Thymios on the report's square (§VII: "or, why not, other Thymios"): the first runs the
# report's behaviour and sees nothing; the second, 30 cm behind it (axle to axle, 19 cm from its
# nose to the first one's back), follows it round, keeping its distance.
#   thymio-fsm scene two_on_square --laps 5 --plot two.png
name: two_on_square
track: square
robots:
  - {machine: square_track, start: [0.1 m, -0.5 m, 0 deg]}
  - {machine: square_follower, start: [-0.2 m, -0.5 m, 0 deg]}
