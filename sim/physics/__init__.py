"""The laws the simulated robot obeys, with no world in them: how wheel speeds move it (kinematics)
and how a ground sensor's light becomes a reading (enki_sensor, Enki's response curve).
"""
__all__: list[str] = []
