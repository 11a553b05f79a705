name: quadruped
description: >-
  Quadruped gait, paper eq. (4) K_Q. The middle legs 3 and 4 are held
  raised at pi/2; legs 1, 2, 5, 6 swing one at a time (order 1 -> 6 -> 2 ->
  5), duty factor 3/4. Period 2.0 s: with three feet down the centre of mass
  sits on an edge of the support triangle whenever a leg swings, so the
  body must shift between keyframes, and that needs time.
period: 2.0
legs: [1, 2, 3, 4, 5, 6]
keyframes:
  - [0, 4pi/3, pi/2, pi/2, pi, 5pi/3]
  - [pi, 5pi/3, pi/2, pi/2, 4pi/3, 0]
  - [4pi/3, 0, pi/2, pi/2, 5pi/3, pi]
  - [5pi/3, pi, pi/2, pi/2, 0, 4pi/3]
