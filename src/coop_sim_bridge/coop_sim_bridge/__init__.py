"""MuJoCo bridge node standing in for the Franka Panda FCI (1 kHz) and ESTUN EtherCAT drives (5 ms) of a cooperative manipulation cell."""
