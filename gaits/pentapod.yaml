name: pentapod
description: >-
  Pentapod gait (gaitstudio's own, for the paper's Fig. 6 comparison: the
  prior work's gaits are not public). Leg 1 (front-left) is held raised at
  pi/2, e.g. for manipulation; legs 4 -> 5 -> 2 -> 3 -> 6 swing one at a
  time (the wave gait's order without leg 1), duty factor 4/5. Period 2.5 s:
  five keyframes of 0.5 s each.
period: 2.5
legs: [1, 2, 3, 4, 5, 6]
keyframes:
  - [pi/2, 3pi/2, 5pi/4, 0, 7pi/4, pi]
  - [pi/2, 7pi/4, 3pi/2, pi, 0, 5pi/4]
  - [pi/2, 0, 7pi/4, 5pi/4, pi, 3pi/2]
  - [pi/2, pi, 0, 3pi/2, 5pi/4, 7pi/4]
  - [pi/2, 5pi/4, pi, 7pi/4, 3pi/2, 0]
