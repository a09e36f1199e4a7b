"""The fog chapter's probes: one colour at three distances."""

from cgfs.scene import Scene
from cgfs.teaching.material.probes import Case, ProbeLibrary

library = ProbeLibrary()


@library.probe("fog", "distances")
def distances():
    scene = Scene(spheres=(), lights=(), background=(0.0, 0.0, 0.0))
    return [Case(((200.0, 100.0, 50.0), t), scene, where=f"t = {t:g}") for t in (1.0, 2.0, 8.0)]
