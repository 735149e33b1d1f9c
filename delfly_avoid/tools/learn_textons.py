# Copyright 2026 delfly_avoid developers
#
# Licensed under the Apache License, Version 2.0 (the "License");
# you may not use this file except in compliance with the License.
# You may obtain a copy of the License at
#
#     http://www.apache.org/licenses/LICENSE-2.0
#
# Unless required by applicable law or agreed to in writing, software
# distributed under the License is distributed on an "AS IS" BASIS,
# WITHOUT WARRANTIES OR CONDITIONS OF ANY KIND, either express or implied.
# See the License for the specific language governing permissions and
# limitations under the License.

"""
Learn a texton dictionary with a Kohonen SOM from images, a video or a rosbag2 bag.

Typical uses, from the shell:
    learn_textons --builtin -o config/textons_default.json      # the packaged default
    learn_textons --images DIR -o my.json
    learn_textons --video flight.avi -o my.json
    learn_textons --bag BAG [--topic /camera/image_raw] -o my.json
"""

import glob
import os
import sys

import cv2

from . import cli
from ..vision.images import IMAGE_MSGTYPES, ImageError, to_gray
from ..vision.som import learn_dictionary


def images_from_folder(folder):
    """Yield (gray image, name) for every readable image file in a folder."""
    for path in sorted(glob.glob(os.path.join(folder, '*'))):
        img = cv2.imread(path, cv2.IMREAD_GRAYSCALE)
        if img is not None:
            yield img, os.path.basename(path)


def images_from_video(path, every=5):
    """Yield every ``every``-th frame of a video file as gray."""
    cap = cv2.VideoCapture(path)
    k = 0
    while True:
        ok, frame = cap.read()
        if not ok:
            break
        if k % every == 0:
            yield cv2.cvtColor(frame, cv2.COLOR_BGR2GRAY), f'{os.path.basename(path)}#{k}'
        k += 1
    cap.release()


def images_from_bag(path, topic=None, every=5):
    """Yield every ``every``-th image (raw or compressed) of a rosbag2 bag as gray."""
    from rosbags.rosbag2 import Reader
    from rosbags.typesys import get_typestore, Stores
    ts = get_typestore(Stores.ROS2_JAZZY)
    with Reader(path) as reader:
        conns = [c for c in reader.connections if c.msgtype in IMAGE_MSGTYPES
                 and (topic is None or c.topic == topic)]
        for k, (conn, _t, raw) in enumerate(reader.messages(connections=conns)):
            if k % every:
                continue
            try:
                yield to_gray(ts.deserialize_cdr(raw, conn.msgtype)), f'{conn.topic}#{k}'
            except ImageError:
                continue


@cli.entry_point('learn_textons')
def main(argv=None):
    """Command-line entry point."""
    ap = cli.ArgumentParser('learn_textons', description=__doc__)
    src = ap.add_mutually_exclusive_group(required=True)
    src.add_argument('--builtin', action='store_true',
                     help='the default training set: photographs shipped in PyPI packages '
                     '(sim.textures.TRAINING_PHOTOS)')
    src.add_argument('--images', metavar='DIR', type=cli.existing_path)
    src.add_argument('--video', metavar='FILE', type=cli.existing_path)
    src.add_argument('--bag', metavar='BAG', type=cli.existing_path)
    ap.add_argument('--topic', default=None, help='image topic in the bag (default: all)')
    ap.add_argument('-o', '--output', required=True)
    ap.add_argument('-n', type=cli.positive_int, default=30,
                    help='number of textons (paper: 30)')
    ap.add_argument('--size', type=cli.positive_int, default=5, help='texton w = h (paper: 5)')
    ap.add_argument('--iterations', type=cli.positive_int, default=30000)
    ap.add_argument('--seed', type=cli.non_negative_int, default=0)
    args = ap.parse_args(argv)
    if args.builtin:
        from ..sim.textures import training_images
        images, names = training_images()
    else:
        gen = (images_from_folder(args.images) if args.images else
               images_from_video(args.video) if args.video else
               images_from_bag(args.bag, args.topic))
        pairs = list(gen)
        images, names = [p[0] for p in pairs], [p[1] for p in pairs]
    if not images:
        given = args.images or args.video or args.bag
        raise cli.UsageError(f'no images found in {given!r}')
    command = 'learn_textons ' + ' '.join(argv if argv is not None else sys.argv[1:])
    d = learn_dictionary(images, n=args.n, w=args.size, h=args.size,
                         iterations=args.iterations, seed=args.seed, sources=names,
                         command=command)
    d.save(args.output)
    info = d.made_by
    print(f'{args.output}: n={d.n} {d.w}x{d.h} from {info["patches"]} patches of '
          f'{len(images)} images; quantisation error {info["quantisation_error_initial"]} '
          f'-> {info["quantisation_error_final"]}; units used {info["units_used"]}/{d.n}')
    return 0


if __name__ == '__main__':
    sys.exit(main())
