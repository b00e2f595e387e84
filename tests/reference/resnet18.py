"""torchvision's ResNet-18 with seeded random weights: its state_dict, an input in [-1, 1],
and its logits and layer4 features after the ImageNet normalisation dul applies inside.
Usage: resnet18.py OUT.safetensors"""
import sys

import torch
import torchvision

import st

torch.manual_seed(0)
model = torchvision.models.resnet18()
with torch.no_grad():
    for name, buf in model.named_buffers():  # non-trivial BatchNorm statistics
        if name.endswith("running_mean"):
            buf.copy_(torch.randn_like(buf) * 0.1)
        elif name.endswith("running_var"):
            buf.copy_(torch.rand_like(buf) + 0.5)
model.eval()
x = torch.rand(2, 3, 64, 64) * 2 - 1
mean = torch.tensor([0.485, 0.456, 0.406]).view(1, 3, 1, 1)
std = torch.tensor([0.229, 0.224, 0.225]).view(1, 3, 1, 1)
with torch.no_grad():
    y = (x + 1) * 0.5
    y = (y - mean) / std
    h = model.maxpool(model.relu(model.bn1(model.conv1(y))))
    h = model.layer4(model.layer3(model.layer2(model.layer1(h))))
    logits = model.fc(torch.flatten(model.avgpool(h), 1))
tensors = {"model." + k: v for k, v in model.state_dict().items()}
tensors.update({"input": x, "layer4": h, "logits": logits})
st.save(sys.argv[1], tensors)
