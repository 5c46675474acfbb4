"""What `softlab mocap info` prints, read by py-c3d: the frame rate, frames,
markers, units and each marker's gaps, every frame read.

Run by bench/process_compare with py-c3d's checkout on PYTHONPATH."""

import sys

import c3d
import numpy


def main(path):
    with open(path, 'rb') as handle:
        reader = c3d.Reader(handle)
        labels = [label.strip() for label in reader.point_labels][:reader.point_used]
        gaps = numpy.zeros(len(labels), dtype=int)
        frames = 0
        for _, points, _ in reader.read_frames(copy=False):
            gaps += points[:, 3] < 0
            frames += 1
        try:
            units = reader.get('POINT:UNITS').string_value.strip()
        except (AttributeError, KeyError):
            units = ''
        print('%s: %g Hz, %d frames, %d markers (%s)' % (path, reader.point_rate, frames, len(labels), units))
        for label, gap in zip(labels, gaps):
            print('  %s: %d gaps' % (label, gap))


if __name__ == '__main__':
    main(sys.argv[1])
