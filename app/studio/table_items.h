#pragma once
// Read-only cells of the studio's tables: numbers sort as numbers (rounded to what is shown).
#include <QString>
#include <QTableWidgetItem>

namespace hmr::studio {

inline QTableWidgetItem* numberItem(double v, int decimals) {
  auto* item = new QTableWidgetItem;
  item->setData(Qt::DisplayRole, QString::number(v, 'f', decimals).toDouble());
  item->setFlags(item->flags() & ~Qt::ItemIsEditable);
  return item;
}

inline QTableWidgetItem* textItem(const QString& s) {
  auto* item = new QTableWidgetItem(s);
  item->setFlags(item->flags() & ~Qt::ItemIsEditable);
  return item;
}

}  // namespace hmr::studio
