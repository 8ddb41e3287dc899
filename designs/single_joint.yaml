# One antagonistic rotary pouch motor, like the test joint of the thesis (chapters 2-5):
# a fixed base link, one joint and a driven link, a pouch and a liquid-metal sensor on each face.
name: single_joint
description: >
  Single antagonistic rotary pouch motor for system identification and control experiments
  (Adibnazari 2020, chapters 2-5). Carries the identified actuator values of Table 2.
stack: thesis
linkage:
  chain:
    base: {name: base, length_mm: 40, width_mm: 32}
    links:
      - name: arm
        length_mm: 40
        joint:
          name: joint
          gap_mm: 1.5
          pouch: {length_mm: 12, width_mm: 12, seal_margin_mm: 1.5}
          # Table 2 (thesis ch. 5): identified pressure-to-stiffness and damping, link inertia.
          identified:
            c_k0_nm_per_rad_psi: 0.5
            c_k1_nm_per_rad_psi: 0.5
            c_b0_nms_per_rad_psi: 0.0001
            c_b1_nms_per_rad_psi: 0.0001
            # not given in the thesis: symmetric limits that admit the pi/3 set-point (docs/model.md §5)
            theta_min_deg: -90
            theta_max_deg: 90
            inertia_kg_m2: 0.001
# The thesis's characterisation rig (ch. 2-4): an Arduino Mega running StandardFirmata, each pump
# switched from 12 V by a PWM pin, EGaIn sensors on constant-current sources and amplifiers, the
# Honeywell ABP 15 psi pressure sensors, and a potentiometer on the joint as the reference angle.
# Mounted with the joint axis vertical, so gravity exerts no torque (the model of thesis 2.1).
hardware:
  board: arduino_mega
  port: /dev/ttyACM0
  sampling_interval_ms: 4       # 5 inputs take 2.6 ms at 57600 baud: a 250 Hz loop
  supply_v: 12
  gravity_direction: [0, -1, 0]
  joints:
    joint:
      angle_pins: [A0, A1]      # top, bottom
      pressure_pins: [A2, A3]
      pump_pins: [2, 3]
      reference: {pin: A4}      # 300 degree potentiometer, 2.5 V at 0 degrees
