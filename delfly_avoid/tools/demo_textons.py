# Copyright 2026 delfly_avoid developers
# SPDX-License-Identifier: Apache-2.0
"""
Run the texton cue over built-in simulated approach sequences; print and plot entropy.

    python -m delfly_avoid.tools.demo_textons [--output demo_output]
"""

import argparse
import os
import sys

import numpy as np

from ..sim import textures
from ..sim.approach import zoom_approach
from ..textons import default_dictionary_path, TextonDictionary, TextonEntropy

SCENES = {
    'office collage': lambda: textures.collage(seed=100),
    'workshop photo': lambda: textures.photograph(textures.TEST_PHOTOS[0]),
    'bookshelf': lambda: textures.make('bookshelf', 2048, seed=55),
    'plain wall': lambda: textures.make('plain', 1024, seed=9),
}


def run(output):
    """Compute entropy over each approach; return {scene: (t, H_all, H_100)}."""
    d = TextonDictionary.load(default_dictionary_path())
    results = {}
    print(f'{"scene":<16}{"H start":>9}{"H end":>8}{"slope bit/s (all)":>19}'
          f'{"slope (s=100)":>15}')
    for name, make in SCENES.items():
        frames = zoom_approach(make(), frames=90)
        t = np.arange(90) / 30.0
        h_all = np.array([TextonEntropy(d, samples=0).entropy(f) for f in frames])
        te = TextonEntropy(d, samples=100, seed=0)
        h_100 = np.array([te.entropy(f) for f in frames])
        results[name] = (t, h_all, h_100)
        print(f'{name:<16}{h_all[0]:>9.2f}{h_all[-1]:>8.2f}'
              f'{np.polyfit(t, h_all, 1)[0]:>19.3f}{np.polyfit(t, h_100, 1)[0]:>15.3f}')
    os.makedirs(output, exist_ok=True)
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(figsize=(7, 4))
    for name, (t, h_all, h_100) in results.items():
        line, = ax.plot(t, h_all, label=f'{name} (all positions)')
        ax.plot(t, h_100, ':', color=line.get_color(), lw=0.8)
        a, b = np.polyfit(t, h_all, 1)
        ax.plot(t, a * t + b, '--', color=line.get_color(), lw=2)
    ax.axhline(2.2, color='k', lw=0.8, ls=':', label='threshold 2.2 bits')
    ax.set_xlabel('time (s), 90 frames at 30 Hz')
    ax.set_ylabel('TMG entropy (bits)')
    ax.set_title('Appearance variation over simulated approaches (dotted: s = 100)')
    ax.legend(fontsize=7)
    fig.tight_layout()
    path = os.path.join(output, 'texton_approach.png')
    fig.savefig(path, dpi=110)
    print(f'figure: {path}')
    return results


def main(argv=None):
    """Command-line entry point."""
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument('--output', default='demo_output')
    args = ap.parse_args(argv)
    run(args.output)
    return 0


if __name__ == '__main__':
    sys.exit(main())
