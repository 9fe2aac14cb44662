#!/usr/bin/env python3
"""Convert matplotlib's sample DEM `jacksboro_fault_dem.npz` into `jacksboro_fault_dem.tif`.

Run once; the GeoTIFF is committed. Needs numpy and GDAL's Python bindings (Debian
`python3-gdal`) and the npz from matplotlib's `mpl-data/sample_data/` folder:

    python3 data/make_jacksboro_dem.py PATH/TO/jacksboro_fault_dem.npz data/jacksboro_fault_dem.tif
"""
import sys

import numpy as np
from osgeo import gdal, osr


def main(src: str, dst: str) -> None:
    dem = np.load(src)
    z = dem["elevation"].astype(np.int16)           # metres, row 0 is the northern edge
    rows, cols = z.shape
    west, north = float(dem["xmin"]), float(dem["ymin"])  # the npz calls the north edge ymin
    dx, dy = float(dem["dx"]), float(dem["dy"])            # degrees per texel
    drv = gdal.GetDriverByName("GTiff")
    out = drv.Create(dst, cols, rows, 1, gdal.GDT_Int16, options=["COMPRESS=DEFLATE", "PREDICTOR=2"])
    out.SetGeoTransform((west, dx, 0.0, north, 0.0, -dy))
    srs = osr.SpatialReference()
    srs.ImportFromEPSG(4326)
    out.SetProjection(srs.ExportToWkt())
    band = out.GetRasterBand(1)
    band.WriteArray(z)
    band.SetUnitType("m")
    out.SetMetadataItem("SOURCE", "matplotlib sample_data jacksboro_fault_dem.npz (USGS 3 arc-second DEM)")
    out.FlushCache()


if __name__ == "__main__":
    main(sys.argv[1], sys.argv[2])
