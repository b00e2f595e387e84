#include "retrieval/report.h"

#include <filesystem>
#include <sstream>

#include <fmt/format.h>
#include <torch/torch.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "core/io/atomic_file.h"
#include "core/io/image_io.h"

namespace fs = std::filesystem;

namespace dul {

namespace {

cv::Mat tile_of(const cv::Mat& img, int size, const cv::Scalar* frame = nullptr) {
  cv::Mat t;
  cv::resize(img, t, cv::Size(size, size), 0, 0, cv::INTER_AREA);
  if (frame) cv::rectangle(t, cv::Rect(0, 0, size, size), *frame, std::max(3, size / 24));
  return t;
}

cv::Mat label_strip(const std::string& text, int width) {
  cv::Mat s(22, width, CV_8UC3, cv::Scalar(255, 255, 255));
  cv::putText(s, text, cv::Point(4, 16), cv::FONT_HERSHEY_SIMPLEX, 0.45, cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
  return s;
}

cv::Mat overlay(const cv::Mat& img, const torch::Tensor& map2d, int size) {
  torch::Tensor m = map2d.detach().to(torch::kCPU, torch::kFloat);
  m = (m - m.min()) / (m.max() - m.min() + 1e-9);
  m = (m * 255).to(torch::kUInt8).contiguous();
  cv::Mat small(static_cast<int>(m.size(0)), static_cast<int>(m.size(1)), CV_8U, m.data_ptr()), heat, color, base;
  cv::resize(small, heat, cv::Size(size, size), 0, 0, cv::INTER_CUBIC);
  cv::applyColorMap(heat, color, cv::COLORMAP_JET);
  cv::resize(img, base, cv::Size(size, size), 0, 0, cv::INTER_AREA);
  cv::Mat out;
  cv::addWeighted(base, 0.55, color, 0.45, 0, out);
  return out;
}

std::string html_escape(const std::string& s) {
  std::string o;
  for (char c : s) o += c == '<' ? "&lt;" : c == '>' ? "&gt;" : c == '&' ? "&amp;" : std::string(1, c);
  return o;
}

std::string markdown_to_html(const std::string& md) {
  std::string html = "<table>\n";
  std::istringstream in(md);
  std::string line;
  bool head = true;
  while (std::getline(in, line)) {
    if (line.rfind("|", 0) != 0) {
      if (!line.empty()) html = "<p>" + html_escape(line) + "</p>\n" + html;
      continue;
    }
    if (line.find("---") != std::string::npos) continue;
    html += "<tr>";
    std::istringstream cells(line.substr(1));
    std::string cell;
    while (std::getline(cells, cell, '|'))
      html += (head ? "<th>" : "<td>") + html_escape(cell) + (head ? "</th>" : "</td>");
    html += "</tr>\n";
    head = false;
  }
  return html + "</table>\n";
}

}  // namespace

std::string write_report(const std::string& dir, const DatasetEvalResult& r, DiffusionUavLoc& model,
                         CrossViewDataset& data, const std::vector<EvalSet>& sets, const ReportOptions& o) {
  fs::create_directories(dir);
  std::string body;
  if (!r.sets.empty() && !sets.empty()) {
    const SetDescriptors& s = r.sets.front();
    const EvalSet& es = sets.front();
    const SampleReader reader(data.options().transform, BadSamplePolicy::Error, nullptr, true, data.text_prompts());
    const int64_t nq = std::min<int64_t>(o.queries, static_cast<int64_t>(s.query_drone.size()));
    std::vector<int64_t> grows(s.gallery_satellite.begin(), s.gallery_satellite.end());
    const torch::Tensor gallery = s.satellite.descriptors.index_select(0, s.satellite.rows_of(grows));
    const int64_t vq = s.drone.variants, vg = s.satellite.variants;
    torch::NoGradGuard ng;
    const torch::Device dev = model->parameters().front().device();
    for (int64_t i = 0; i < nq; ++i) {
      const size_t qi = static_cast<size_t>(i * static_cast<int64_t>(s.query_drone.size()) / std::max<int64_t>(1, nq));
      const size_t row = s.query_drone[qi];
      // The best over both sides' variants (turns), as the scoring takes it.
      const torch::Tensor q =
          s.drone.descriptors.slice(0, static_cast<int64_t>(row) * vq, static_cast<int64_t>(row + 1) * vq);
      const torch::Tensor scores = torch::mm(q, gallery.t()).amax(0).view({-1, vg}).amax(1);
      const auto top = std::get<1>(scores.topk(std::min<int64_t>(o.top_k, scores.size(0))));
      const int64_t label = s.drone.labels[row];
      const std::string uav_path = s.drone.paths[row];
      const DroneItem* item = nullptr;
      for (const auto& d : es.query_drone)
        if (d.image == uav_path) item = &d;
      std::vector<cv::Mat> tiles{tile_of(read_image(uav_path, cv::IMREAD_COLOR), o.tile)};
      if (item && item->text_key.empty() && !item->prompt.empty())
        tiles.push_back(tile_of(read_image(item->prompt, cv::IMREAD_COLOR), o.tile));
      for (int64_t k = 0; k < top.size(0); ++k) {
        const size_t g = s.gallery_satellite[static_cast<size_t>(top[k].item<int64_t>())];
        const cv::Scalar frame = s.satellite.labels[g] == label ? cv::Scalar(0, 200, 0) : cv::Scalar(0, 0, 230);
        tiles.push_back(tile_of(read_image(s.satellite.paths[g], cv::IMREAD_COLOR), o.tile, &frame));
      }
      cv::Mat grid;
      cv::hconcat(tiles, grid);
      cv::vconcat(
          label_strip(fmt::format("query {} (place {:04d}): UAV, prompt, top-{} satellites", qi, label, top.size(0)),
                      grid.cols),
          grid, grid);
      const std::string grid_name = fmt::format("topk_{}.png", i);
      write_image((fs::path(dir) / grid_name).string(), grid);

      // Heatmaps of the query and its best satellite.
      std::string heat_name;
      if (item) {
        const auto d = reader.drone(*item, 0, false);
        const size_t best = s.gallery_satellite[static_cast<size_t>(top[0].item<int64_t>())];
        SatelliteItem sat_item{s.satellite.paths[best], "", "", s.satellite.labels[best]};
        const auto sat = reader.satellite(sat_item, 0, false);
        const auto img = d->image.unsqueeze(0).to(dev), pr = d->prompt.unsqueeze(0).to(dev),
                   pri = d->priors.unsqueeze(0).to(dev), mask = d->prior_mask.unsqueeze(0).to(dev);
        const torch::Tensor response = model->uav_response(img, pr, pri, mask)[0];
        const torch::Tensor zq = model->predict_latent(img, pr, pri, mask)[0],
                            zs = model->satellite_latent(sat->image.unsqueeze(0).to(dev))[0];
        const torch::Tensor agree = (zq / zq.norm() * (zs / zs.norm())).sum(0) * zq.size(1) * zq.size(2);
        cv::Mat heat;
        cv::hconcat(std::vector<cv::Mat>{overlay(read_image(uav_path, cv::IMREAD_COLOR), response, o.tile),
                                         overlay(read_image(sat_item.image, cv::IMREAD_COLOR), agree, o.tile)},
                    heat);
        cv::vconcat(label_strip("UAV response | agreement with the best satellite", heat.cols), heat, heat);
        heat_name = fmt::format("heatmap_{}.png", i);
        write_image((fs::path(dir) / heat_name).string(), heat);
      }
      body += fmt::format("<h3>query {}</h3><img src=\"{}\">{}\n", qi, grid_name,
                          heat_name.empty() ? "" : "<br><img src=\"" + heat_name + "\">");
    }
  }
  const std::string html = "<!doctype html><html><head><meta charset=\"utf-8\"><title>" + html_escape(o.title) +
                           "</title><style>body{font-family:sans-serif} td,th{padding:2px 8px;border-bottom:1px solid "
                           "#ccc}</style></head><body>"
                           "<h1>" +
                           html_escape(o.title) + "</h1>\n" +
                           markdown_to_html(o.table_markdown.empty() ? r.markdown() : o.table_markdown) +
                           "<h2>Queries</h2>\n" + body + "</body></html>\n";
  const std::string path = (fs::path(dir) / "report.html").string();
  write_file_atomic(path, html);
  return path;
}

}  // namespace dul
