# trc_markers.py MODEL.osim BODYKIN.sto OUT.trc [BLANK]: the markers of MODEL along the body
# frames of `hypoload bodykin` (centre + R (location - mass centre), body-fixed X-Y-Z angles), in
# mm, as a .trc; BLANK names a marker left blank in every 4th frame. Used by gen_mocap.sh and
# gen_static.sh (tests/mocap/).
import math, re, sys
osim, bk, out = sys.argv[1:4]
blank = sys.argv[4] if len(sys.argv) > 4 else None  # a marker left blank in every 4th frame
x = open(osim).read()
com = {b: list(map(float, c.split())) for b, c in re.findall(r'<Body name="(\w+)">\s*<mass>[^<]*</mass>\s*<mass_center>([^<]*)</mass_center>', x)}
marks = [(n, b, list(map(float, l.split()))) for n, b, l in
         re.findall(r'<Marker name="(\w+)">\s*<socket_parent_frame>/bodyset/(\w+)</socket_parent_frame>\s*<location>([^<]*)</location>', x)]
lines = open(bk).read().splitlines()
h = lines.index('endheader')
names = lines[h + 1].split('\t')
rows = [list(map(float, l.split())) for l in lines[h + 2:] if l.strip()]
col = {n: i for i, n in enumerate(names)}
def rot(a, b, c):  # body-fixed X-Y-Z: R = Rx(a) Ry(b) Rz(c)
    ca, sa, cb, sb, cc, sc = math.cos(a), math.sin(a), math.cos(b), math.sin(b), math.cos(c), math.sin(c)
    rx = [[1, 0, 0], [0, ca, -sa], [0, sa, ca]]
    ry = [[cb, 0, sb], [0, 1, 0], [-sb, 0, cb]]
    rz = [[cc, -sc, 0], [sc, cc, 0], [0, 0, 1]]
    mm = lambda p, q: [[sum(p[i][k] * q[k][j] for k in range(3)) for j in range(3)] for i in range(3)]
    return mm(mm(rx, ry), rz)
with open(out, 'w') as f:
    n, nm = len(rows), len(marks)
    f.write('PathFileType\t4\t(X/Y/Z)\t%s\n' % out.split('/')[-1])
    f.write('DataRate\tCameraRate\tNumFrames\tNumMarkers\tUnits\tOrigDataRate\tOrigDataStartFrame\tOrigNumFrames\n')
    f.write('100\t100\t%d\t%d\tmm\t100\t1\t%d\n' % (n, nm, n))
    f.write('Frame#\tTime\t' + '\t\t\t'.join(m[0] for m in marks) + '\n')
    f.write('\t\t' + '\t'.join('X%d\tY%d\tZ%d' % (k + 1, k + 1, k + 1) for k in range(nm)) + '\n\n')
    for i, r in enumerate(rows):
        vals = []
        for name, b, loc in marks:
            p = [r[col[b + '_' + a]] for a in 'XYZ']
            R = rot(*(math.radians(r[col[b + '_O' + a]]) for a in 'xyz'))
            d = [loc[k] - com[b][k] for k in range(3)]
            g = [p[k] + sum(R[k][j] * d[j] for j in range(3)) for k in range(3)]
            vals.append('\t\t' if name == blank and i % 4 == 3 else '\t'.join('%.4f' % (1000 * v) for v in g))
        f.write('%d\t%.5f\t%s\n' % (i + 1, r[0], '\t'.join(vals)))
