# Run with pvpython: reads DIR/frames.xdmf of a run whose topology changed and prints, for the
# first and the last frame, each block's cell and point counts as "time block cells points" lines
# (the body first, then the separated faces when there are some, then the tools).
import os
import sys

from paraview import servermanager
from paraview.simple import XDMFReader

reader = XDMFReader(FileNames=[os.path.join(sys.argv[1], "frames.xdmf")])
reader.UpdatePipelineInformation()
times = list(reader.TimestepValues)
for time in (times[0], times[-1]):
    reader.UpdatePipeline(time)
    data = servermanager.Fetch(reader)
    blocks = [data.GetBlock(b) for b in range(data.GetNumberOfBlocks())] if data.IsA("vtkMultiBlockDataSet") else [data]
    for number, block in enumerate(blocks):
        print("%.17g %d %d %d" % (time, number, block.GetNumberOfCells(), block.GetNumberOfPoints()))
