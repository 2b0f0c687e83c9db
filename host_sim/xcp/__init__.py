"""XCP on CAN, the master's side: the objects and the A2L file from the firmware's DWARF
(a2l), the seed & key (key), and a pyxcp session with DAQ and the bus budget (master).
"""
