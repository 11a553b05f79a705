# HEBI Daisy hexapod (the paper's robot). Figures and choices: robots/DAISY.md.
name: daisy
urdf: daisy.urdf                 # relative to this file
base_link: base_link             # the URDF link of the body
standing_height: 0.21            # [m] body origin above flat ground
stride_length: 0.14              # [m] L of the task-space mapping
swing_clearance: 0.08            # [m] h of the task-space mapping
foot_radius: 0.02                # [m] contact point = foot frame origin - radius * z
legs:                            # column order of the gait matrices (ERRATA numbering)
  - name: "1"                    # front-left
    foot: L1_foot
    joints: [L1_J1_base, L1_J2_shoulder, L1_J3_elbow]
    nominal_foot: [0.55, 0.50]
  - name: "2"                    # front-right
    foot: L2_foot
    joints: [L2_J1_base, L2_J2_shoulder, L2_J3_elbow]
    nominal_foot: [0.55, -0.50]
  - name: "3"                    # middle-left
    foot: L3_foot
    joints: [L3_J1_base, L3_J2_shoulder, L3_J3_elbow]
    nominal_foot: [0.0, 0.55]
  - name: "4"                    # middle-right
    foot: L4_foot
    joints: [L4_J1_base, L4_J2_shoulder, L4_J3_elbow]
    nominal_foot: [0.0, -0.55]
  - name: "5"                    # rear-left
    foot: L5_foot
    joints: [L5_J1_base, L5_J2_shoulder, L5_J3_elbow]
    nominal_foot: [-0.55, 0.50]
  - name: "6"                    # rear-right
    foot: L6_foot
    joints: [L6_J1_base, L6_J2_shoulder, L6_J3_elbow]
    nominal_foot: [-0.55, -0.50]
