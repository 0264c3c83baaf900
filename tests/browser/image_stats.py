#!/usr/bin/python3
"""Pixel statistics of a PNG, for tests that check a picture is not blank.

Usage: image_stats.py FILE.png [--region X0 Y0 X1 Y1]
Prints one JSON object: width, height (of the whole image), and over the region
(default: all of it) the number of distinct colours, the fraction of pixels that
differ from the most common colour (the background) by more than 8 in some
channel, and the standard deviation of the grey level.
"""
import argparse
import json
import sys

try:
    import numpy as np
    from PIL import Image
except ImportError as error:
    sys.stderr.write("image_stats.py: python3-pil and python3-numpy are needed: %s\n" % error)
    sys.exit(2)


def stats(path, region=None):
    image = Image.open(path)
    width, height = image.size
    pixels = np.asarray(image.convert("RGB"), dtype=np.int16)
    if region:
        x0, y0, x1, y1 = region
        pixels = pixels[y0:y1, x0:x1]
    flat = pixels.reshape(-1, 3)
    values, counts = np.unique(flat, axis=0, return_counts=True)
    background = values[np.argmax(counts)]
    differs = (np.abs(flat - background) > 8).any(axis=1)
    return {
        "width": width,
        "height": height,
        "colours": int(len(values)),
        "non_background": float(differs.mean()),
        "background": [int(c) for c in background],
        "grey_std": float(flat.mean(axis=1).std()),
    }


def main():
    parser = argparse.ArgumentParser(description="pixel statistics of a PNG")
    parser.add_argument("png")
    parser.add_argument("--region", type=int, nargs=4, metavar=("X0", "Y0", "X1", "Y1"))
    args = parser.parse_args()
    print(json.dumps(stats(args.png, args.region)))


if __name__ == "__main__":
    main()
