# Opens powderflow's ParaView files with ParaView's own readers (run with pvpython):
#   pvpython scripts/paraview_check.py RUN.xmf DIR/particles.pvd
# Checks that the .pvd series and the XDMF sidecar ("Xdmf Reader", XDMF 2) load with the same
# time steps and, frame by frame, the same positions and point arrays. Exit status 1 on mismatch.
import sys

from paraview import servermanager as sm
from paraview.simple import PVDReader, XDMFReader

ARRAYS = ["id", "species", "radius", "velocity", "angular_velocity"]


def max_difference(a, b, what):
    n = a.GetNumberOfValues()
    if n != b.GetNumberOfValues():
        sys.exit("%s: %d values from XDMF, %d from the .vtp" % (what, n, b.GetNumberOfValues()))
    return max((abs(a.GetValue(i) - b.GetValue(i)) for i in range(n)), default=0.0)


def main(xmf, pvd_file):
    pvd = PVDReader(FileName=pvd_file)
    xdmf = XDMFReader(FileNames=[xmf])
    pvd.UpdatePipelineInformation()
    xdmf.UpdatePipelineInformation()
    times = list(pvd.TimestepValues)
    if list(xdmf.TimestepValues) != times:
        sys.exit("time steps differ: .pvd %s, XDMF %s" % (times, list(xdmf.TimestepValues)))
    worst = 0.0
    for t in times:
        pvd.UpdatePipeline(t)
        xdmf.UpdatePipeline(t)
        a, b = sm.Fetch(xdmf), sm.Fetch(pvd)
        worst = max(worst, max_difference(a.GetPoints().GetData(), b.GetPoints().GetData(), "positions"))
        for name in ARRAYS:
            if b.GetPointData().GetArray(name) is not None:
                worst = max(worst, max_difference(a.GetPointData().GetArray(name),
                                                  b.GetPointData().GetArray(name), name))
    print("%d time steps, %d points per frame; max |XDMF - .vtp| = %g" % (len(times), b.GetNumberOfPoints(), worst))
    sys.exit(0 if worst == 0.0 else 1)


if __name__ == "__main__":
    if len(sys.argv) != 3:
        sys.exit("usage: pvpython paraview_check.py RUN.xmf DIR/particles.pvd")
    main(sys.argv[1], sys.argv[2])
