name: walktest
description: 'Alternating tripod, paper eq. (1) K_T. Tripods {1, 4, 5} and {2, 3, 6} swing in turn (duty factor 1/2); two keyframes, one per contact change. Period 1.2 s: the fastest library gait; with three feet always down the centre of mass stays well inside the support triangle, so no body shift is needed.'
period: 1.2  # [s] per gait cycle
legs: ["1", "2", "3", "4", "5", "6"]
keyframes:  # phases [rad]; 0 = liftoff, pi = touchdown
  - [0, pi/2, pi, 0, 0, pi]
  - [pi, 0, 0, pi, pi, 0]
