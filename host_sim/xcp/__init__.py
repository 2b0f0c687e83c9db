"""XCP on CAN, the master's side: the objects from the firmware ELF's symbols and DWARF
(a2l), the A2L file (a2l_write) with its XCP blocks and A2ML (a2l_xcp), the seed & key (key),
a pyxcp session with DAQ and the bus budget (master), and the slave's answer times (latency).
"""
