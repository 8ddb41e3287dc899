# The 3-DOF serial manipulator of thesis Fig. 4: three rotary pouch motors whose axes lie in the
# fabrication plane at different directions, so the flat laminate reaches points in 3-D.
name: manipulator_3dof
description: >
  3-DOF millimetre-scale laminate manipulator (Adibnazari 2020, Fig. 4): joint 1 across the
  chain, joint 2 oblique with its axis at 55 degrees to the chain, joint 3 across the chain
  after a 30 degree turn.
stack: thesis
linkage:
  chain:
    base: {name: base, length_mm: 36, width_mm: 34}
    links:
      - name: link1
        length_mm: 34
        joint:
          name: j1
          gap_mm: 1.0
          pouch: {length_mm: 8, width_mm: 9}
      - name: link2
        length_mm: 40
        joint:
          name: j2
          axis_deg: 55
          gap_mm: 1.0
          pouch: {length_mm: 8, width_mm: 9}
      - name: link3
        length_mm: 34
        heading_deg: 30
        joint:
          name: j3
          gap_mm: 1.0
          pouch: {length_mm: 8, width_mm: 9}
# The bench: one Arduino Mega (StandardFirmata) reads 15 of its 16 analog inputs, a potentiometer
# on every joint for calibration, and drives six pumps. Mounted hanging from its base, the chain
# pointing down (gravity along +x, the chain's direction), so the flat laminate is where gravity leaves it.
hardware:
  board: arduino_mega
  port: /dev/ttyACM0
  sampling_interval_ms: 10      # 15 inputs take 7.8 ms at 57600 baud: a 100 Hz loop
  gravity_direction: [1, 0, 0]
  joints:
    j1:
      angle_pins: [A0, A1]
      pressure_pins: [A2, A3]
      pump_pins: [2, 3]
      reference: {pin: A4}
    j2:
      angle_pins: [A5, A6]
      pressure_pins: [A7, A8]
      pump_pins: [5, 6]
      reference: {pin: A9}
    j3:
      angle_pins: [A10, A11]
      pressure_pins: [A12, A13]
      pump_pins: [7, 8]
      reference: {pin: A14}
