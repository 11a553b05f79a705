name: wave
description: >-
  Wave gait, paper eq. (2) K_W with the first row fixed by ERRATA
  ([0, 7pi/5, 6pi/5, 9pi/5, 8pi/5, pi]). One leg swings at a time, order
  1 -> 4 -> 5 -> 2 -> 3 -> 6; duty factor 5/6. Period 2.4 s: six swings per
  cycle, so each swing gets 0.4 s, and the slow cycle leaves time for the
  body to follow the changing five-foot support polygon.
period: 2.4
legs: [1, 2, 3, 4, 5, 6]
keyframes:
  - [0, 7pi/5, 6pi/5, 9pi/5, 8pi/5, pi]
  - [pi, 8pi/5, 7pi/5, 0, 9pi/5, 6pi/5]
  - [6pi/5, 9pi/5, 8pi/5, pi, 0, 7pi/5]
  - [7pi/5, 0, 9pi/5, 6pi/5, pi, 8pi/5]
  - [8pi/5, pi, 0, 7pi/5, 6pi/5, 9pi/5]
  - [9pi/5, 6pi/5, pi, 8pi/5, 7pi/5, 0]
