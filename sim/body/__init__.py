"""The robot's body on a floor: what its ground sensors read of a track (floor) and the noise on its
wheels and sensors (noise).
"""
__all__: list[str] = []
